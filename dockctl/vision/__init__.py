"""The rendered camera (model.md secs. 6.3, 6.4): frames of the platform's markers drawn
through water (render), read by OpenCV's ArUco detector (detect), called by the core at each
frame of a case (frames). It needs OpenCV (`pip install dockctl[vision]`); nothing else of
dockctl imports it unless a campaign asks for `camera.model: rendered`."""
