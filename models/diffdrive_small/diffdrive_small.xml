<!--
  A small differential-drive robot for two Pololu 37D 50:1 12 V gearmotors (the realistic
  robot of docs/realistic-robot.md): models/diffdrive with a lighter, narrower chassis, light
  wheels, and the motors derived from the gearmotor's data sheet by tools/datasheet_robot.py.

  Conventions (the paper's, as models/diffdrive): q = (x, y, theta) of O, the midpoint of the
  wheel axle, origin of the chassis body and of its free joint; theta = 0 faces +y, forward is
  local +y, world (-sin theta, cos theta); wheel 1 at x = +E, wheel 2 at x = -E; hinge axes -x,
  so a positive joint velocity of either wheel rolls the robot forward. The centre of mass of
  the whole robot is exactly at O. Every number is listed, with its unit and source, in
  README.md beside this file.
-->
<mujoco model="diffdrive_small">
  <compiler angle="radian" autolimits="true"/>

  <!-- as models/diffdrive: Euler, elliptic cones, impratio 10 (see its README) -->
  <option timestep="0.001" integrator="Euler" cone="elliptic" impratio="10"/>

  <extension>
    <plugin plugin="nh_mj.dcmotor"/>
  </extension>

  <default>
    <default class="diffdrive">
      <geom contype="0" conaffinity="0" group="2"/>
      <default class="wheel">
        <!-- no bearing damping here: scenarios set the gearbox's no-load friction with
             robot.wheel_damping (tools/datasheet_robot.py derives it) -->
        <joint type="hinge" axis="-1 0 0" damping="0"/>
        <default class="wheel_collision">
          <!-- as models/diffdrive: ellipsoid point contact, rolling radius 0.05 m; solref in
               direct form with damping = 1/timestep (rescaled with the timestep by the build) -->
          <geom type="ellipsoid" size="0.015 0.05 0.05" contype="1" conaffinity="1" group="3"
                condim="3" priority="2" friction="1.5 0.005 0.0001" solref="-100000 -1000"
                solimp="0.99 0.99 0.001"/>
        </default>
        <default class="wheel_visual">
          <geom type="cylinder" size="0.05 0.015" zaxis="1 0 0" rgba="0.15 0.15 0.15 1"/>
        </default>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.02" contype="1" conaffinity="1" group="3" condim="1"
              priority="1" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="motor">
        <!-- ctrl = terminal voltage (V); ctrlrange = the gearmotor's rated 12 V; gear = its
             nominal 50:1; armature = rotor inertia at the motor shaft (kg m^2), from an
             assumed 20 ms mechanical time constant (tools/datasheet_robot.py) -->
        <general gear="50" ctrlrange="-12 12" armature="1.11775e-06"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- body frame at O, at wheel-axle height (wheel radius P = 0.05 m) -->
    <body name="chassis" childclass="diffdrive" pos="0 0 0.05">
      <freejoint name="root"/>
      <!-- 2.3 kg: deck, two gearmotors, battery, electronics; inertia of a uniform
           0.2 x 0.3 x 0.06 m box about O -->
      <inertial pos="0 0 0" mass="2.3" diaginertia="0.01794 0.0083567 0.0249167"/>
      <camera name="track" mode="trackcom" pos="0 -1.5 1" xyaxes="1 0 0 0 0.55 0.83"/>
      <geom name="deck" type="box" size="0.1 0.15 0.03" pos="0 0 0.04" rgba="0.2 0.6 0.4 1"/>
      <geom name="nose" type="box" size="0.03 0.015 0.01" pos="0 0.135 0.08"
            rgba="0.9 0.3 0.1 1"/>
      <!-- casters 1 mm above the floor, as models/diffdrive -->
      <geom name="caster_front" class="caster" pos="0 0.12 -0.029"/>
      <geom name="caster_rear" class="caster" pos="0 -0.12 -0.029"/>
      <body name="wheel1" pos="0.12 0 0" childclass="wheel">
        <joint name="wheel1"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="1.25e-4 7e-5 7e-5"/>
        <geom name="wheel1_collision" class="wheel_collision"/>
        <geom name="wheel1_visual" class="wheel_visual"/>
      </body>
      <body name="wheel2" pos="-0.12 0 0" childclass="wheel">
        <joint name="wheel2"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="1.25e-4 7e-5 7e-5"/>
        <geom name="wheel2_collision" class="wheel_collision"/>
        <geom name="wheel2_visual" class="wheel_visual"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- DC motors from the data sheet (tools/datasheet_robot.py): L (H), R (Ohm),
         Ka (V s/rad), KN (N m/A; the stall torque through the gearbox, so KN < Ka) -->
    <plugin name="motor1" class="motor" joint="wheel1" plugin="nh_mj.dcmotor">
      <config key="L" value="0.00218182"/>
      <config key="R" value="2.18182"/>
      <config key="Ka" value="0.0110425"/>
      <config key="KN" value="0.00748871"/>
    </plugin>
    <plugin name="motor2" class="motor" joint="wheel2" plugin="nh_mj.dcmotor">
      <config key="L" value="0.00218182"/>
      <config key="R" value="2.18182"/>
      <config key="Ka" value="0.0110425"/>
      <config key="KN" value="0.00748871"/>
    </plugin>
  </actuator>
</mujoco>
