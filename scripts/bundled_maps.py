"""Regenerate the bundled maps in maps/ (run from the repository root).

    python scripts/bundled_maps.py

The PNGs are committed; this script documents exactly how they were made.
White = free, black = occupied.
"""

from pathlib import Path

import numpy as np
from PIL import Image

from fluidplan import gallery


def save(free: np.ndarray, name: str) -> None:
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8), "L").save(Path("maps") / name)
    print(f"maps/{name}: {free.shape[1]} x {free.shape[0]}, {free.mean():.1%} free")


def main() -> None:
    Path("maps").mkdir(exist_ok=True)
    # the seed's Figure 1: a closed room with three polygonal obstacles
    save(gallery.fig1(128), "fig1.png")
    # rooms with doors: a small building
    save(gallery.rooms(150, 200, room=24, door=4, wall=2, extra=0.3, seed=7), "rooms.png")
    # walls 3 thick with doors 6 wide: a 10 x 3 robot must turn to pass
    save(gallery.doors(120, 160, door=6, wall=3, seed=3), "narrow_door.png")
    # an L-shaped corridor 9 wide
    save(gallery.l_corridor(96, width=9), "l_corridor.png")


if __name__ == "__main__":
    main()
