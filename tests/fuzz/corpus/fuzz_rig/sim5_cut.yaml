%YAML:1.0
---
frame_rate: 30.
volume_min: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1500., 0., -1500. ]
volume_max: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 1500., 2200., 1500. ]
cameras:
   -
      name: cam0
      image_width: 320
      image_height: 240
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 2.7712812921102039e+02, 0., 1.5650000000000000e+02, 0.,
             2.7768238546944241e+02, 1.2150000000000000e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 1
         cols: 5
         dt: d
         data: [ -1.0000000000000001e-01, 2.0000000000000000e-02,
             -1.0000000000000000e-03, 8.0000000000000004e-04, 0. ]
      R: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1., 0., -6.1232339957367660e-17, 1.7736427443451765e-17,
             -9.5713026002474477e-01, 2.8965784184959381e-01,
             -5.8607325465318880e-17, -2.8965784184959381e-01,
             -9.5713026002474477e-01 ]
      T: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 0., 9.0927374702350744e+02, 4.2453764559781775e+03 ]
   -
      name: cam1
      image_width: 320
      image_height: 240
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 2.8864764084342778e+02, 0., 158., 0.,
             2.8922493612511465e+02, 1.2050000000000000e+02, 0., 0., 1. ]
      d