<!-- The diffdrive robot with one trailer on a floor, with a light, a camera that follows it and a top view. -->
<mujoco model="diffdrive_trailer scene">
  <include file="diffdrive_trailer.xml"/>

  <statistic center="0 0 0.1" extent="3"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-25" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="2 2"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <!-- infinite floor; its friction is mixed with the wheels' (max) -->
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" condim="3"/>
    <!-- top view of the paper's scenario: circle of radius 2 m about the origin, start at (3, 0) -->
    <camera name="top" pos="0.5 0 12" xyaxes="1 0 0 0 1 0" fovy="40"/>
  </worldbody>
</mujoco>
