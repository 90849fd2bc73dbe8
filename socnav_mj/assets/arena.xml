<!-- The static look of every socnav_mj world: floor, light, cameras.
     Agents (robot and humans) are added in code by socnav_mj.world.builder. -->
<mujoco model="socnav_arena">
  <option timestep="0.025" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <!-- off-screen MSAA costs ~40 % per frame on software GL (llvmpipe): off -->
    <quality shadowsize="0" offsamples="0" numslices="20"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.93 0.93 0.93" rgb2="0.86 0.86 0.86"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
  </asset>
  <worldbody>
    <!-- The floor never collides (contype/conaffinity 0): agents slide on planar joints. -->
    <geom name="floor" type="plane" size="30 30 0.1" material="floor" contype="0" conaffinity="0"/>
    <light name="sun" pos="0 0 20" dir="0.3 0.3 -1" directional="true" castshadow="false"
           diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <camera name="top" pos="0 0 22" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <camera name="perspective" pos="0 -14 12" xyaxes="1 0 0 0 0.65 0.76" fovy="45"/>
  </worldbody>
</mujoco>
