<!--
  The diffdrive robot of models/diffdrive towing one passive on-axle trailer (issue 20).

  The tractor is models/diffdrive/diffdrive.xml verbatim: same bodies, joints, geoms,
  actuators, classes and names, so nh_mj.sim.robot_model finds them (MJCF's include cannot
  add a child to a body of the included file, hence a copy; tests/test_trailer_model.py
  checks that the copy compiles to the same tractor). Conventions as there: q = (x, y, theta)
  of O, the midpoint of the tractor's wheel axle, origin of the chassis body and its free
  joint; theta = 0 faces +y, forward is local +y, world (-sin theta, cos theta).

  The trailer (nh_mj/core/trailer.py, trailer_dynamics.py): body trailer1, a child of the
  chassis hinged about z at O by the joint hitch1 (trailer heading theta1 = theta0 + hitch1,
  so the hitch angle phi = theta0 - theta1 = -hitch1); its axle midpoint d = 0.5 m behind O
  along the trailer's -y, its centre of mass exactly there (the reduced model's assumption);
  two passive contact wheels like the tractor's (hinge axes -x, no actuator, no damping),
  trailer1_wheel_right at local x = +Et, trailer1_wheel_left at x = -Et. Every number is
  listed, with its unit and source, in README.md beside this file.
-->
<mujoco model="diffdrive_trailer">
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
      <!-- trailer 1: hitched at O of the chassis (this body's origin), axle midpoint at
           local (0, -0.5, 0), at wheel-axle height like O -->
      <body name="trailer1" pos="0 0 0">
        <joint name="hitch1" type="hinge" axis="0 0 1" damping="0"/>
        <!-- centre of mass at the axle midpoint; the frame (2.5 kg) inertia that of a
             uniform 0.34 x 0.4 x 0.06 m box -->
        <inertial pos="0 -0.5 0" mass="2.5" diaginertia="0.0340833 0.0248333 0.0574167"/>
        <geom name="trailer1_deck" type="box" size="0.17 0.2 0.03" pos="0 -0.5 0"
              rgba="0.8 0.6 0.2 1"/>
        <geom name="trailer1_drawbar" type="box" size="0.01 0.15 0.01" pos="0 -0.15 0"
              rgba="0.3 0.3 0.3 1"/>
        <body name="trailer1_wheel_right" pos="0.2 -0.5 0" childclass="wheel">
          <joint name="trailer1_wheel_right"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="3.125e-4 1.75e-4 1.75e-4"/>
          <geom name="trailer1_wheel_right_collision" class="wheel_collision"/>
          <geom name="trailer1_wheel_right_visual" class="wheel_visual"/>
        </body>
        <body name="trailer1_wheel_left" pos="-0.2 -0.5 0" childclass="wheel">
          <joint name="trailer1_wheel_left"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="3.125e-4 1.75e-4 1.75e-4"/>
          <geom name="trailer1_wheel_left_collision" class="wheel_collision"/>
          <geom name="trailer1_wheel_left_visual" class="wheel_visual"/>
        </body>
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
