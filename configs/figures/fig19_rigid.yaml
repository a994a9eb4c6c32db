# Fig. 19: rigid robots with 3 degrees of freedom (x, y, theta) passing obstacles:
# a rectangle and a triangle (shapes in cells; body x forward, body y left).
version: 1
map: ../../maps/figures/forest.png
source_model: distributed
goal: [86, 50]
planner: {method: fdc, rho: 3}
robots:
  - name: rectangle
    start: [8, 12, 0]
    shape: {type: rectangle, length: 9, width: 4}
  - name: triangle
    start: [8, 86, 0]
    shape: {type: polygon, points: [[-3, -2.5], [4, 0], [-3, 2.5]]}
