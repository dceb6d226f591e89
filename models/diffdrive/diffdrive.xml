<!--
  Differential-drive robot of the nh-mj testbed (Fu et al., IEEE TSMC 2018, plant (50)-(52)).

  Conventions (the paper's): q = (x, y, theta) of O, the midpoint of the wheel axle, which is
  the origin of the chassis body and of its free joint. The robot's forward direction is its
  local +y axis, world (-sin theta, cos theta); the axle is local x. Wheel 1 sits at x = +E
  (its forward push turns the robot counter-clockwise), wheel 2 at x = -E. Both hinge axes are
  -x, so a positive joint velocity of either wheel rolls the robot forward.

  The centre of mass of the whole robot is exactly at O (the paper's model has no Coriolis
  terms): the chassis inertia is explicit and centred at O, the wheels sit symmetrically on
  the axle, and the two casters carry no mass. Every number is listed, with its unit and
  source, in README.md beside this file.
-->
<mujoco model="diffdrive">
  <compiler angle="radian" autolimits="true"/>

  <!-- Euler (semi-implicit; joint damping implicit): implicitfast would add velocity
       derivatives of built-in actuators but has none from engine plugins, so with the
       nh_mj.dcmotor motors it is no better, and Euler keeps the plugin and MuJoCo's built-in
       <dcmotor> on identical math (tools/bench_plugin.py). The motors' back-EMF damping is
       explicit: stable for timestep < 2 x the electromechanical time constant (0.2 s).
       Elliptic cones with impratio 10: friction harder than the normal contact. -->
  <option timestep="0.001" integrator="Euler" cone="elliptic" impratio="10"/>

  <extension>
    <plugin plugin="nh_mj.dcmotor"/>
  </extension>

  <default>
    <default class="diffdrive">
      <geom contype="0" conaffinity="0" group="2"/>
      <default class="wheel">
        <!-- no bearing damping: the paper's model (50) has none; scenarios add it with
             robot.wheel_damping to study unmodelled friction -->
        <joint type="hinge" axis="-1 0 0" damping="0"/>
        <default class="wheel_collision">
          <!-- ellipsoid: a point contact under the axle (no scrub torque when turning, unlike a
               cylinder's line contact), rolling radius = its y, z semi-axes.
               solref in direct form (-stiffness -damping, 1/s^2 and 1/s): MuJoCo's contact
               velocity constraint is a damper that omits the centripetal term, so on a turn
               the contact slips sideways at v1*v2*dmax/damping; damping = 1/timestep is the
               largest stable value (one-step decay of slip): rescale it with the timestep. -->
          <!-- mu = 1.5 (high-grip rubber): from the paper's initial state the law asks ~64 N
               of traction per wheel (1.3 g), more than mu = 1 gives; priority 2 makes the
               wheel's own friction the contact's, so a scenario can change it -->
          <geom type="ellipsoid" size="0.015 0.05 0.05" contype="1" conaffinity="1" group="3"
                condim="3" priority="2" friction="1.5 0.005 0.0001" solref="-100000 -1000"
                solimp="0.99 0.99 0.001"/>
        </default>
        <default class="wheel_visual">
          <geom type="cylinder" size="0.05 0.015" zaxis="1 0 0" rgba="0.15 0.15 0.15 1"/>
        </default>
      </default>
      <default class="caster">
        <!-- frictionless (condim 1), and priority so the floor's friction does not apply -->
        <geom type="sphere" size="0.02" contype="1" conaffinity="1" group="3" condim="1"
              priority="1" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="motor">
        <!-- ctrl = terminal voltage (V); ctrlrange = supply limit; armature = rotor inertia at
             the motor shaft (kg m^2), reflected to the wheel by gear^2 -->
        <general gear="5" ctrlrange="-48 48" armature="1e-5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- body frame at O, at wheel-axle height (wheel radius P = 0.05 m) -->
    <body name="chassis" childclass="diffdrive" pos="0 0 0.05">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="8.3" diaginertia="0.25 0.2 0.39305"/>
      <camera name="track" mode="trackcom" pos="0 -3 2" xyaxes="1 0 0 0 0.55 0.83"/>
      <geom name="deck" type="box" size="0.2 0.24 0.03" pos="0 0 0.04" rgba="0.2 0.4 0.8 1"/>
      <geom name="nose" type="box" size="0.05 0.02 0.01" pos="0 0.22 0.08" rgba="0.9 0.3 0.1 1"/>
      <!-- casters 1 mm above the floor: the wheels carry the weight, a caster only catches the
           chassis when the motor reaction torque pitches it -->
      <geom name="caster_front" class="caster" pos="0 0.2 -0.029"/>
      <geom name="caster_rear" class="caster" pos="0 -0.2 -0.029"/>
      <body name="wheel1" pos="0.25 0 0" childclass="wheel">
        <joint name="wheel1"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="6.25e-4 3.5e-4 3.5e-4"/>
        <geom name="wheel1_collision" class="wheel_collision"/>
        <geom name="wheel1_visual" class="wheel_visual"/>
      </body>
      <body name="wheel2" pos="-0.25 0 0" childclass="wheel">
        <joint name="wheel2"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="6.25e-4 3.5e-4 3.5e-4"/>
        <geom name="wheel2_collision" class="wheel_collision"/>
        <geom name="wheel2_visual" class="wheel_visual"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- DC motors (controller notes section 8): L (H), R (Ohm), Ka (V s/rad), KN (N m/A) -->
    <plugin name="motor1" class="motor" joint="wheel1" plugin="nh_mj.dcmotor">
      <config key="L" value="5e-3"/>
      <config key="R" value="1"/>
      <config key="Ka" value="0.05"/>
      <config key="KN" value="0.05"/>
    </plugin>
    <plugin name="motor2" class="motor" joint="wheel2" plugin="nh_mj.dcmotor">
      <config key="L" value="5e-3"/>
      <config key="R" value="1"/>
      <config key="Ka" value="0.05"/>
      <config key="KN" value="0.05"/>
    </plugin>
  </actuator>
</mujoco>
