# A nested ArUco layout on the platform top (model.md sec. 6.3): four large markers that a
# camera on the 3 m DP plane resolves (0.28 m: about five pixels a bit from 3 m at 640 px and
# 90 deg) and four small ones near the centre that stay in view below the large ones' exit
# (0.10 m: in view down to about 0.2 m above the platform). Positions are the markers'
# centres in the platform plane (x north, y east, from the platform's centre) and sides their
# outer black borders, as OpenCV's detector reports their corners. Printed matte on a white
# board (reflectance 0.85, a white paint's), black 0.05, on a sand seabed (0.25).
family: DICT_4X4_50
board_side_m: 1.0
white: 0.85
black: 0.05
seabed: 0.25
markers:
  - {id: 0, x: -0.26, y: -0.26, side: 0.28}
  - {id: 1, x: -0.26, y: 0.26, side: 0.28}
  - {id: 2, x: 0.26, y: 0.26, side: 0.28}
  - {id: 3, x: 0.26, y: -0.26, side: 0.28}
  - {id: 4, x: -0.07, y: -0.07, side: 0.10}
  - {id: 5, x: -0.07, y: 0.07, side: 0.10}
  - {id: 6, x: 0.07, y: 0.07, side: 0.10}
  - {id: 7, x: 0.07, y: -0.07, side: 0.10}
