<!--
  Quarter vehicle standing on an actuated road plate (the paper's excitation, eq. 19).

  The plate's slide joint road_z is prescribed: before every step the rollout sets its position
  and velocity from the road profile (x_r and its piecewise-linear rate). It is made very heavy and
  gravity-compensated so that, inside a multi-stage (RK4) step, it moves on that straight line and
  the tire forces do not deflect it. In a batch (hps_mujoco.model.build_plate_batch) all copies
  stand on this one plate, each with its own copy of the tire tendon and sensor below.

  Tire: the fixed tendon `tire` (length x_u - x_r) with stiffness kt = 2.8e6 N/m (section 3.1) and
  spring length (ms + mu) g / kt = 9793 kg * 9.81 m/s^2 / 2.8e6 N/m = 0.034310 m, so that at
  qpos = 0 it carries the static load (ms + mu) g. A tendon spring is bilateral (the paper's tire
  never leaves the road); the rollout can make it unilateral. No tire damping (section 3.1).
-->
<mujoco model="quarter_vehicle_on_plate">
  <include file="quarter_vehicle.xml"/>
  <worldbody>
    <body name="road_plate" pos="0 0 -0.02" gravcomp="1">
      <joint name="road_z" type="slide" axis="0 0 1"/>
      <!-- 1e9 kg: a prescribed-motion plate; its inertia makes the tire forces (up to ~1e7 N for a
           batch of 256) negligible on it: under RK4 it sags < 1e-7 m within a 1 ms step -->
      <geom name="plate" type="box" size="1.0 0.6 0.02" mass="1e9" rgba="0.4 0.4 0.45 1"
            contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <tendon>
    <!-- kt = 2.8e6 N/m (section 3.1); springlength (ms + mu) g / kt m -->
    <fixed name="tire" stiffness="2.8e6" springlength="0.0343101">
      <joint joint="unsprung_z" coef="1"/>
      <joint joint="road_z" coef="-1"/>
    </fixed>
  </tendon>
  <sensor>
    <!-- tire length x_u - x_road (m), evaluated at the start of each step -->
    <tendonpos name="tire_length" tendon="tire"/>
  </sensor>
</mujoco>
