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
# The point model fitted to what OpenCV's detector finds in frames of this pattern rendered
# with the default camera (model.md sec. 6.4; `dockctl calibrate-camera --frames 4`): the share
# of markers found by apparent side [px] (rows) and contrast exp(-c r) (columns), and the
# corners' pixel noise.
calibration:
  side_edges_px: [0.0, 10.0, 14.0, 20.0, 28.0, 40.0, 56.0, 80.0, 10000.0]
  contrast_edges: [0.0, 0.03, 0.07, 0.15, 0.25, 0.4, 0.6, 1.01]
  found:
    - [0.0033, 0.0122, 0.0052, 0.0052, 0.1077, 0.1186, 0.1616]
    - [0.0052, 0.0026, 0.0026, 0.0052, 0.1995, 0.2557, 0.2047]
    - [0.0041, 0.0092, 0.0052, 0.4175, 0.6753, 0.5, 0.3763]
    - [0.003, 0.02, 0.0052, 0.614, 0.7371, 0.6579, 0.4944]
    - [0.0052, 0.0026, 0.0026, 0.6237, 0.3685, 0.939, 0.9936]
    - [0.0052, 0.148, 0.2934, 0.8086, 0.7254, 0.9689, 0.99]
    - [0.197, 0.3889, 0.3889, 0.7178, 0.5531, 0.868, 0.9092]
    - [0.3128, 0.4286, 0.4683, 0.5476, 0.8101, 0.9698, 0.9989]
  pixel_noise_px: 0.2223
  fitted: >-
    dockctl calibrate-camera --frames 4: height_m 0.3/0.5/0.8/1.2/1.8/2.5/3/3.5, offset_m 0/0.15/0.3, tilt_rad 0/0.1, attenuation_per_m 0.15/0.4/0.7/1/1.3, lamp 2/4/8; fitted at lamp 4; 19380 markers in view over the lamps, 9749 found
