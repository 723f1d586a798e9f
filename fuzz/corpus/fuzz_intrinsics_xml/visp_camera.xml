<?xml version="1.0"?>
<root>
  <!-- Hand-written fixture in the layout of ViSP's vpXmlParserCamera. -->
  <camera>
    <name>depth_camera</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>582.7315</px>
      <py>580.6412</py>
      <u0>326.6087</u0>
      <v0>215.0127</v0>
    </model>
    <model>
      <type>perspectiveProjWithDistortion</type>
      <px>561.2043</px>
      <py>559.8779</py>
      <u0>327.3116</u0>
      <v0>214.8853</v0>
      <!-- undistorted -> distorted -->
      <kud>-0.2147</kud>
      <!-- distorted -> undistorted -->
      <kdu>0.2315</kdu>
    </model>
  </camera>
</root>
