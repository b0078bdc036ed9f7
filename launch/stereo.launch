<launch>
  <!-- The stereo nodelet on its own: roslaunch launch/stereo.launch [mode:=sgbm|passthrough]
       [left_image:=...] [right_image:=...] [left_info:=...] [right_info:=...] [input:=...]
       [num_disparities:=64] [max_range:=10] [pixel_step:=1] [manager:=NAME] ...
       sgbm: rectified left/right images + camera infos -> OpenCV StereoSGBM -> cloud;
       passthrough: a vendor cloud (x, y, z FLOAT32) re-framed and range-filtered.
       The cloud goes to $(arg points) in frame $(arg frame_id) (x forward, y left, z up). -->
  <arg name="name" default="stereo"/>
  <!-- Empty: run standalone; else load into this nodelet manager. -->
  <arg name="manager" default=""/>
  <arg name="mode" default="sgbm"/>
  <arg name="frame_id" default="stereo_link"/>
  <arg name="points" default="stereo/points"/>
  <!-- sgbm inputs (rectified) -->
  <arg name="left_image" default="stereo/left/image_rect"/>
  <arg name="right_image" default="stereo/right/image_rect"/>
  <arg name="left_info" default="stereo/left/camera_info"/>
  <arg name="right_info" default="stereo/right/camera_info"/>
  <arg name="approximate_sync" default="true"/>
  <arg name="queue_size" default="5"/>
  <!-- passthrough input; input_optical: the vendor cloud is in an optical frame (z forward) -->
  <arg name="input" default="stereo/vendor_points"/>
  <arg name="input_optical" default="false"/>
  <!-- cv::StereoSGBM (P1 / P2 = 0: 8 / 32 * channels * block_size^2) -->
  <arg name="sgbm_mode" default="SGBM"/>
  <arg name="min_disparity" default="0"/>
  <arg name="num_disparities" default="64"/>
  <arg name="block_size" default="5"/>
  <arg name="P1" default="0"/>
  <arg name="P2" default="0"/>
  <arg name="uniqueness_ratio" default="10"/>
  <arg name="speckle_window_size" default="100"/>
  <arg name="speckle_range" default="2"/>
  <arg name="disp12_max_diff" default="1"/>
  <!-- cloud: range limit [m] (.inf = none) and pixel subsampling -->
  <arg name="max_range" default="10.0"/>
  <arg name="pixel_step" default="1"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" output="screen"
        args="$(eval ('load orchard_drivers/Stereo ' + manager) if manager else 'standalone orchard_drivers/Stereo')">
    <remap from="stereo/points" to="$(arg points)"/>
    <rosparam subst_value="true">
      mode: $(arg mode)
      frame_id: $(arg frame_id)
      left_image: $(arg left_image)
      right_image: $(arg right_image)
      left_info: $(arg left_info)
      right_info: $(arg right_info)
      approximate_sync: $(arg approximate_sync)
      queue_size: $(arg queue_size)
      input: $(arg input)
      input_optical: $(arg input_optical)
      sgbm_mode: $(arg sgbm_mode)
      min_disparity: $(arg min_disparity)
      num_disparities: $(arg num_disparities)
      block_size: $(arg block_size)
      P1: $(arg P1)
      P2: $(arg P2)
      uniqueness_ratio: $(arg uniqueness_ratio)
      speckle_window_size: $(arg speckle_window_size)
      speckle_range: $(arg speckle_range)
      disp12_max_diff: $(arg disp12_max_diff)
      max_range: $(arg max_range)
      pixel_step: $(arg pixel_step)
    </rosparam>
  </node>
</launch>
