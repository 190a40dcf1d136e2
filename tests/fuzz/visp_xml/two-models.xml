<?xml version="1.0"?>
<root>
  <!--This file stores intrinsic camera parameters used
   in the vpCameraParameters Class of ViSP available
   at https://visp.inria.fr/download/ .
   It can be read with the parse method of
   the vpXmlParserCamera class.-->
  <camera>
    <!--Name of the camera-->
    <name>test_cam</name>
    <!--Size of the image on which camera calibration was performed-->
    <image_width>640</image_width>
    <image_height>480</image_height>
    <!--Intrinsic camera parameters computed for each projection model-->
    <model>
      <!--Projection model type-->
      <type>perspectiveProjWithoutDistortion</type>
      <!--Pixel ratio-->
      <px>530.00213781086927</px>
      <py>529.98461986021778</py>
      <!--Principal point-->
      <u0>319.47560658936646</u0>
      <v0>239.46874389311714</v0>
    </model>
    <model>
      <!--Projection model type-->
      <type>perspectiveProjWithDistortion</type>
      <!--Pixel ratio-->
      <px>530.00213781086927</px>
      <py>529.98461986021778</py>
      <!--Principal point-->
      <u0>319.47560658936646</u0>
      <v0>239.46874389311714</v0>
      <!--Undistorted to distorted distortion parameter-->
      <kud>0.033399923267433115</kud>
      <!--Distorted to undistorted distortion parameter-->
      <kdu>-0.033823983516322938</kdu>
    </model>
  </camera>
</root>
