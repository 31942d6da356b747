name: q
seed: "5"
