name: swept_tuples
sweep:
  predock.adaptation: [[200, 500, 200, 100, 100, 100], [100, 100, 100, 50, 50, 50]]
