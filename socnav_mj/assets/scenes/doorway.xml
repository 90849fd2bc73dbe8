<mujoco model="doorway">
  <!-- Two 5 m x 6 m rooms joined by a 1.2 m door: a bottleneck. -->
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="0" offsamples="0" numslices="20"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.93 0.93 0.93" rgb2="0.86 0.86 0.86"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
  </asset>
  <default>
    <geom rgba="0.3 0.28 0.26 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="30 30 0.1" material="floor" rgba="1 1 1 1"/>
    <light name="sun" pos="0 0 20" dir="0.3 0.3 -1" directional="true" castshadow="false"
           diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <geom name="wall_north" type="box" pos="0 3.1 0.5" size="5.2 0.1 0.5"/>
    <geom name="wall_south" type="box" pos="0 -3.1 0.5" size="5.2 0.1 0.5"/>
    <geom name="wall_west" type="box" pos="-5.1 0 0.5" size="0.1 3.0 0.5"/>
    <geom name="wall_east" type="box" pos="5.1 0 0.5" size="0.1 3.0 0.5"/>
    <geom name="door_upper" type="box" pos="0 1.8 0.5" size="0.1 1.2 0.5"/>
    <geom name="door_lower" type="box" pos="0 -1.8 0.5" size="0.1 1.2 0.5"/>
    <site name="robot_start" pos="-4.2 0 0"/>
    <site name="robot_goal" pos="4.2 0 0"/>
  </worldbody>
</mujoco>
