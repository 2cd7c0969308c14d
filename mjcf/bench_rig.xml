<!--
  Strut test bench (section 2.4 of the paper): the hydro-pneumatic strut between a fixed base and a
  driven piston rod. The bench strokes the rod sinusoidally (30 mm amplitude at 1 Hz in the paper)
  about its equilibrium at 60 mm of rod extension, the gas charged to 4.5 MPa at that position.

  - base: welded to the world (no joint), carries the cylinder (bore d1 = 190 mm, Table 1).
  - rod: the piston rod (d2 = 150 mm, Table 1) on the slide joint `stroke`, axis pointing down, so
    qpos is the strut compression x from the equilibrium position (x > 0 pushes the rod in) and
    qvel is xdot (> 0: the compression stroke), the sign convention of hps_mujoco.strut.
  - strut: the fixed tendon of length -x (the extension from equilibrium, like the vehicle's strut
    tendon). Its nonlinear force is computed by hps_mujoco.strut and injected through MuJoCo's
    passive callback along this tendon, by the same handler the vehicle uses.
  - drive: a motor on `stroke` (the bench's hydraulic actuator); hps_mujoco.rig prescribes the motion
    and sets the drive force from MuJoCo's inverse dynamics, and the sensor `drive_force` reads it.
    The strut force is the drive force less the rod's inertia and weight (a compensated load cell).

  The rod mass is our choice (the paper gives none); it does not enter the strut force. All geoms
  are visual only (contype = conaffinity = 0).
-->
<mujoco model="hps_bench_rig">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <body name="base" pos="0 0 0">
      <geom name="bed" type="box" size="0.4 0.4 0.05" pos="0 0 0.05" mass="500" rgba="0.3 0.3 0.35 1"
            contype="0" conaffinity="0"/>
      <!-- cylinder, bore d1 = 190 mm (Table 1), drawn 400 mm long -->
      <geom name="cylinder" type="cylinder" size="0.105 0.2" pos="0 0 0.3" mass="150" rgba="0.2 0.4 0.7 1"
            contype="0" conaffinity="0"/>
      <site name="cylinder_mount" pos="0 0 0.1" size="0.02"/>
    </body>
    <!-- rod at equilibrium: 60 mm of extension above the cylinder head (section 2.4) -->
    <body name="rod" pos="0 0 0.66">
      <joint name="stroke" type="slide" axis="0 0 -1"/>
      <!-- piston rod d2 = 150 mm (Table 1), 20 kg (our choice) -->
      <geom name="piston_rod" type="cylinder" size="0.075 0.2" mass="20" rgba="0.75 0.75 0.78 1"
            contype="0" conaffinity="0"/>
      <site name="rod_eye" pos="0 0 0.2" size="0.02"/>
    </body>
  </worldbody>
  <tendon>
    <!-- strut extension from equilibrium (m): length -x; compression x = -length -->
    <fixed name="strut">
      <joint joint="stroke" coef="-1"/>
    </fixed>
  </tendon>
  <actuator>
    <!-- the bench actuator: force along `stroke` (N, > 0 pushes the rod in) -->
    <motor name="drive" joint="stroke" gear="1"/>
  </actuator>
  <sensor>
    <jointpos name="displacement" joint="stroke"/>
    <jointvel name="velocity" joint="stroke"/>
    <actuatorfrc name="drive_force" actuator="drive"/>
  </sensor>
</mujoco>
