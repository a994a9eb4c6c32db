# Figs. 1-3 of Li & Bui (1998): a closed room with three polygonal obstacles,
# one point source S+ and one sink S- (the seed's own set-up, Eq. 7).
version: 1
map: ../../maps/figures/fig1.png
source_model: point
sources: [{at: [6, 6], rate: 1.0}]
goal: [57, 57]
