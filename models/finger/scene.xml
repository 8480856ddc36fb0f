<!-- The paper's scene: the finger of finger.xml wrapped round the free end of the cantilever of
     ../beam/beam.xml. yieldgrasp.model builds the same scene for any scenario with MjSpec. -->
<mujoco model="yieldgrasp scene">
  <include file="finger.xml"/>
  <include file="../beam/beam.xml"/>

  <option timestep="0.001" integrator="discrete" solver="Newton" cone="elliptic" impratio="100"
          tolerance="1e-10" iterations="200" gravity="0 0 0"/>

  <statistic center="0.2 0 -0.05" extent="0.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="-90" elevation="-10" offwidth="1280" offheight="960"/>
    <map force="0.002"/>
    <scale forcewidth="0.004" contactwidth="0.01" contactheight="0.002"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0.2 -0.6 0.8" dir="0 0.6 -0.8" directional="true"/>
    <geom name="floor" pos="0 0 -0.35" size="0 0 0.05" type="plane" material="groundplane" contype="0" conaffinity="0"/>
    <camera name="side" pos="0.2 -0.75 -0.08" xyaxes="1 0 0 0 0 1"/>
    <camera name="closeup" pos="0.55 0 0" xyaxes="0 1 0 0 0 1" fovy="20"/>
  </worldbody>

  <keyframe>
    <!-- The finger closed round the beam: q = (0, pi/2, pi/2). -->
    <key name="closed" qpos="0.4 0 0 0.5 0.5 0.5 0.5 0 1.5707963267948966 1.5707963267948966"/>
  </keyframe>
</mujoco>
