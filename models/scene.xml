<!-- The paper's scene (Abdeetedal & Kermani 2016, Sec. IV): the finger of finger/finger.xml wrapped round the
     free end of the cantilever of beam/beam.xml. `python -m mujoco.viewer --mjcf=models/scene.xml` opens it.
     yieldgrasp.model.build_scene makes the same scene for any scenario with MjSpec (tests/test_model.py checks
     that the two agree for the paper scenario). -->
<mujoco model="yieldgrasp paper">
  <!-- The finger first: its keyframe "closed" (finger/finger.xml) then sets the first qpos values, the hand's,
       and MuJoCo fills the rod's with qpos0, the straight rod at rest. -->
  <include file="finger/finger.xml"/>
  <include file="beam/beam.xml"/>

  <!-- primalnoslip (MuJoCo 4.2): friction rows re-solved without compliance inside Newton, the one no-slip
       MuJoCo allows with flexes (simulation.noslip_iterations in the scenario). -->
  <option timestep="0.001" integrator="discrete" solver="Newton" cone="elliptic" impratio="100"
          tolerance="1e-10" iterations="200" gravity="0 0 0" noslip_iterations="5">
    <flag primalnoslip="enable"/>
  </option>

  <statistic center="0.2 0 -0.05" extent="0.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1280" offheight="960"/>
    <map force="0.002"/>
    <scale forcewidth="0.004"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0.2 -0.6 0.8" dir="0 0.6 -0.8" directional="true"/>
    <geom name="floor" pos="0 0 -0.36" size="0 0 0.05" type="plane" material="groundplane" contype="0" conaffinity="0"/>
    <camera name="side" pos="0.22 -0.88 -0.1" xyaxes="1 0 0 0 0 1" fovy="45"/>
  </worldbody>

</mujoco>
