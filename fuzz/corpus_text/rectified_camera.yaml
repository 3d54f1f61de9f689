# The rectified cam0 (OpenCV stereoRectify, alpha 0) that the dense ground truth beside this file
# belongs to; a loader whose rectification differs must not use it.
resolution: [188, 120]
intrinsics: [109.25238050468977, 109.25238050468977, 90.738643646240234, 63.878726959228516] #fx, fy, cx, cy
baseline_m: 0.1100778421917373
