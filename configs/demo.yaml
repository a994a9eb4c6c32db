# The demo of `make demo`: one solve on a small building, then every robot and
# every start of starts.csv planned from that single potential (the seed's reuse).
version: 1
map: ../maps/rooms.png          # 200 x 150 cells, white = free
frame: grid                     # x = column, y = row, origin at the top-left pixel
goal: [185, 12]                 # the sink: the top-right room
source_model: distributed       # every free cell emits, the goal drains: no stagnant water
solver: {method: multigrid, tol: 1.0e-10}
planner: {method: shortest}
speed: {alpha: 1.0, min: 0.05, max: 1.0}
robots:
  - {name: scout, start: [12, 138]}
  - {name: courier, start: [104, 80]}
  - {name: visitor, start: [14, 14, 0]}
starts: demo_starts.csv         # many point starts sharing the same potential
