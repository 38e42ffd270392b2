# Tune on one split, report on the other (docs/corpus.md). Constants are set by measuring on `tune`
# only; the README's results are the `report` split's. About a third of the corpus is for tuning, and
# each split holds every kind of scene: a cave, SubT tunnel sections and generated mines of every size.
tune:
  - subt-tunnel-loops
  - subt-cave-west
  - gen-small-101
  - gen-small-102
  - gen-medium-201
  - gen-medium-205
  - gen-medium-206
  - gen-large-303
report:
  - lava-tube-indian
  - subt-tunnel-entry
  - subt-tunnel-south
  - gen-small-103
  - gen-small-104
  - gen-small-105
  - gen-small-106
  - gen-medium-202
  - gen-medium-203
  - gen-medium-204
  - gen-medium-207
  - gen-large-301
  - gen-large-302
