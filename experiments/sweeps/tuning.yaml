# docs/tuning.md, "The comparison": every method of `pathplan tune` at equal episode budgets.
# Run and report: pathplan report tuning experiments/sweeps/tuning.yaml --out runs/tune-comparison --doc docs/tuning.md --force
# The cases run in this order, one tune at a time, so that a study stopped early has the cheap
# parts complete; a finished tune is kept, a stopped one is run again.
name: tuning
description: REINFORCE, random search, CMA-ES and TPE on fig1 and 20 suite worlds at budgets 10^4-10^6.
experiment: paper
methods: [reinforce, random, cma, tpe]
seeds: [0, 1, 2]
world_sets:
  # the suite worlds at 20 evenly spaced difficulty ranks of worlds/suite/index.csv
  # (ranks round(linspace(0, 49, 20))), in rank order
  suite20: [
    ../../worlds/suite/suite-008.yaml, ../../worlds/suite/suite-009.yaml, ../../worlds/suite/suite-032.yaml,
    ../../worlds/suite/suite-044.yaml, ../../worlds/suite/suite-040.yaml, ../../worlds/suite/suite-030.yaml,
    ../../worlds/suite/suite-035.yaml, ../../worlds/suite/suite-048.yaml, ../../worlds/suite/suite-020.yaml,
    ../../worlds/suite/suite-025.yaml, ../../worlds/suite/suite-049.yaml, ../../worlds/suite/suite-000.yaml,
    ../../worlds/suite/suite-039.yaml, ../../worlds/suite/suite-038.yaml, ../../worlds/suite/suite-013.yaml,
    ../../worlds/suite/suite-036.yaml, ../../worlds/suite/suite-019.yaml, ../../worlds/suite/suite-004.yaml,
    ../../worlds/suite/suite-010.yaml, ../../worlds/suite/suite-033.yaml,
  ]
cases:
  - {name: fig1, worlds: [../../worlds/fig1.yaml], budgets: [10000, 100000], holdout: 10000}
  - {name: suite20, worlds: suite20, budgets: [10000], holdout: 1000}
  - {name: alone, worlds: suite20, each: true, budgets: [10000], holdout: 1000}
  - {name: suite20, worlds: suite20, budgets: [100000], holdout: 1000}
  - {name: fig1, worlds: [../../worlds/fig1.yaml], budgets: [1000000], holdout: 10000}
  # 10 episodes per world per score instead of 100: ten times the scores for the black-box tuners
  - {name: suite20-n10, worlds: suite20, budgets: [10000, 100000], holdout: 1000, n: 10}
