"""Writes ground.png, the 4 x 4 checker every generator uses as the ground's base colour."""

from pathlib import Path

from PIL import Image

HERE = Path(__file__).resolve().parent
LIGHT, DARK = (220, 200, 160), (60, 80, 100)

image = Image.new("RGB", (4, 4))
for y in range(4):
    for x in range(4):
        image.putpixel((x, y), LIGHT if (x + y) % 2 == 0 else DARK)
image.save(HERE / "ground.png", optimize=True)
