<!--
  Empty scene into which hps_mujoco.model attaches N copies of a vehicle unit (prefix c<i>/),
  side by side along x. Only options, a light and a visual ground live here.
-->
<mujoco model="hps_batch">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" directional="true"/>
  </worldbody>
</mujoco>
