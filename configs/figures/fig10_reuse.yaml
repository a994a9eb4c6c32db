# Fig. 10: one solve of the fluid model, reused for robots anywhere on the map
# (the distributed source: every free cell emits, the goal drains).
version: 1
map: ../../maps/figures/rooms.png
source_model: distributed
goal: [60, 36]
planner: {method: fdc, rho: 3}
robots:
  - {name: robot A, start: [10, 10]}
  - {name: robot B, start: [86, 86]}
  - {name: robot C, start: [12, 84]}
  - {name: robot D, start: [84, 12]}
