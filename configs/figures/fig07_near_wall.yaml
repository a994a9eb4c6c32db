# Figs. 7-8: the source S+ right beside a wall.  Near the wall the flow is not
# radial, so the Steepest Falling Method first runs perpendicular to the wall;
# the Flow Direction Correction (Eq. 22-24) finds the shorter way.
version: 1
map: ../../maps/figures/room.png
source_model: point
sources: [{at: [8, 1], rate: 1.0}]
goal: [56, 32]
planner: {method: sfm, rho: 3, tighten: false}
robots:
  - {name: SFM, start: [8, 1]}
