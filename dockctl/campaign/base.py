"""What every scenario section shares: strict, frozen pydantic models and fixed-length tuples."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, Strict


def Floats(n: int) -> object:  # noqa: N802 - a type
    """A tuple of n numbers, written as a YAML list (a list is not a tuple in strict mode,
    so the tuple is lax and its items strict)."""
    return Annotated[tuple[(Annotated[float, Strict()],) * n], Field(strict=False)]


class Section(BaseModel):
    # strict: a string is not a number nor a boolean (as the JSON Schema says)
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
