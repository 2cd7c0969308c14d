<!--
  Quarter vehicle for the heightfield road mode (hps_mujoco.hfield): the unit that is attached, once
  per candidate, to a carriage that drives it forward along x over a MuJoCo heightfield.

  The vehicle is mjcf/quarter_vehicle.xml, unchanged (bodies, slide joints, strut tendon,
  accelerometer). This file adds the tire:

  - tire_patch: the tire's contact patch, a body with the vertical slide joint patch_z. It stays on
    the road surface: before every step the rollout sets its height and rate to the heightfield
    surface under the tire (MuJoCo's triangulated hfield surface at the patch's world x, y, at the
    start and the end of the step). Like the road plate of plate_road.xml it is made very heavy and
    gravity-compensated, so that inside a multi-stage (RK4) step it moves on that straight line and
    the tire force does not deflect it.
  - tire: the fixed tendon (length x_u - x_patch) with stiffness kt = 2.8e6 N/m (section 3.1) and
    spring length (ms + mu) g / kt = 0.034310 m, so that at qpos = 0 it carries the static load.
    The tire stiffness is this MJCF element and nothing else: the tire force is
    kt * (springlength - (x_u - x_patch)), one spring per wheel, whatever the grid or the number of
    triangles under the wheel. No tire damping (section 3.1).
  - unilateral: the rollout's passive callback cancels the tendon's pull when it is stretched past
    its spring length, so a wheel that leaves the road carries no load (and nothing pulls it back).

  hps_mujoco.model / hps_mujoco.hfield overwrite the masses and the tire from the parameter
  dataclasses. All geoms are visual only (contype = conaffinity = 0): the tire is not a MuJoCo
  contact (see hps_mujoco/hfield.py for why) and copies in a batch never touch.
-->
<mujoco model="quarter_vehicle_on_hfield">
  <include file="quarter_vehicle.xml"/>
  <worldbody>
    <body name="tire_patch" pos="0 0 0" gravcomp="1">
      <joint name="patch_z" type="slide" axis="0 0 1"/>
      <!-- 1e7 kg: a prescribed-motion patch; its inertia makes the tire force negligible on it -->
      <geom name="patch" type="cylinder" size="0.35 0.004" pos="0 0 0.004" mass="1e7"
            rgba="0.9 0.2 0.2 1" contype="0" conaffinity="0"/>
      <site name="patch_center" pos="0 0 0" size="0.02"/>
    </body>
  </worldbody>
  <tendon>
    <!-- kt = 2.8e6 N/m (section 3.1); springlength (ms + mu) g / kt m -->
    <fixed name="tire" stiffness="2.8e6" springlength="0.0343101">
      <joint joint="unsprung_z" coef="1"/>
      <joint joint="patch_z" coef="-1"/>
    </fixed>
  </tendon>
  <sensor>
    <!-- tire length x_u - x_road (m), evaluated at the start of each step -->
    <tendonpos name="tire_length" tendon="tire"/>
  </sensor>
</mujoco>
