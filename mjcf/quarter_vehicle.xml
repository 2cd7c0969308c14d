<!--
  Quarter vehicle of a mining dump truck (Yang et al. 2026, section 3.1, eq. 19).

  Two vertical slide joints in the world frame: sprung_z (body) and unsprung_z (wheel), each
  measured from static equilibrium, so qpos = 0 is the equilibrium and x_s, x_u of eq. 19 are the
  joint positions. The strut is the fixed tendon `strut` (length x_s - x_u: extension positive,
  zero at equilibrium); its nonlinear force is computed by hps_mujoco.strut and injected through
  MuJoCo's passive callback along this tendon. The tire spring is not here: it joins the wheel to
  the road and lives in the road scene (plate_road.xml).

  Masses are the paper's defaults; hps_mujoco.model overwrites them from QuarterVehicleParams.
  All geoms are visual only (contype = conaffinity = 0): copies in a batch never touch.
-->
<mujoco model="quarter_vehicle">
  <worldbody>
    <body name="sprung_mass" pos="0 0 1.6">
      <joint name="sprung_z" type="slide" axis="0 0 1"/>
      <!-- ms = 8123.5 kg, section 3.1 -->
      <geom name="sprung_body" type="box" size="0.9 0.7 0.25" mass="8123.5" rgba="0.85 0.6 0.1 1"
            contype="0" conaffinity="0"/>
      <site name="strut_top" pos="0 0 -0.25" size="0.05"/>
    </body>
    <body name="unsprung_mass" pos="0 0 0.7">
      <joint name="unsprung_z" type="slide" axis="0 0 1"/>
      <!-- mu = 1669.5 kg, section 3.1; a 1.4 m tyre drawn as a cylinder about y -->
      <geom name="wheel" type="cylinder" size="0.7 0.3" euler="90 0 0" mass="1669.5"
            rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"/>
      <site name="strut_bottom" pos="0 0 0" size="0.05"/>
      <site name="tire_contact" pos="0 0 -0.7" size="0.03"/>
    </body>
  </worldbody>
  <tendon>
    <!-- strut deflection: tendon length x_s - x_u (m); compression x = -length -->
    <fixed name="strut">
      <joint joint="sprung_z" coef="1"/>
      <joint joint="unsprung_z" coef="-1"/>
    </fixed>
  </tendon>
  <sensor>
    <!-- body accelerometer: proper acceleration, m/s^2; sprung mass acceleration = reading - g -->
    <accelerometer name="sprung_accelerometer" site="strut_top"/>
    <!-- strut length x_s - x_u (m) and its rate (m/s), evaluated at the start of each step -->
    <tendonpos name="strut_length" tendon="strut"/>
    <tendonvel name="strut_rate" tendon="strut"/>
  </sensor>
</mujoco>
