"""cli: the command line, and the only place that prints for users and picks exit codes."""
