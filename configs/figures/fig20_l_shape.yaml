# Fig. 20: an L-shaped robot through an S-shaped passage: it must turn twice.
version: 1
map: ../../maps/figures/s_bend.png
source_model: distributed
goal: [68, 70]
planner: {method: fdc, rho: 3}
robots:
  - name: L robot
    start: [10, 12, 0]
    shape: {type: polygon, points: [[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]]}
