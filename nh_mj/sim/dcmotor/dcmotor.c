// nh_mj.dcmotor: an armature-controlled DC motor as a MuJoCo actuator plugin.
//
// Electrical model (per motor, motor-shaft quantities):
//
//     L dI/dt + R I + Ka w = V,        tau_motor = KN I,
//
// with V the terminal voltage (the actuator's control, clamped to ctrlrange), w the motor
// shaft speed and I the armature current.  The actuator's own `gear` n maps the joint to the
// shaft: w = n * qvel (MuJoCo's actuator_velocity) and the joint torque is n * KN * I
// (MuJoCo multiplies actuator_force = KN I by the gear).  Joint damping, motor armature
// (the actuator's `armature` attribute, reflected by n^2) and force limits are MuJoCo's.
//
// MJCF configuration, one plugin instance per actuator:
//
//     <actuator>
//       <plugin joint="wheel1" plugin="nh_mj.dcmotor" gear="5" ctrlrange="-48 48">
//         <config key="L" value="5e-3"/>   inductance (H), >= 0; 0: algebraic current
//         <config key="R" value="1"/>      resistance (Ohm), > 0
//         <config key="Ka" value="0.05"/>  back-EMF constant (V s/rad), >= 0
//         <config key="KN" value="0.05"/>  torque constant (N m/A), >= 0
//         <config key="Imax" value="20"/>  optional current limit (A), > 0
//       </plugin>
//     </actuator>
//
// State: the current I, one mjtNum in plugin_state, so mj_resetData, mj_copyData,
// mj_getState/mj_setState (mjSTATE_PLUGIN) and mujoco.batch carry it.  plugin_data holds
// only the parsed configuration, a function of the model alone.
//
// Time stepping (timestep h).  Over step k the voltage V_k and the shaft speed w_k
// (actuator_velocity, evaluated by mj_forward at the start of the step) are held, and the
// current follows the exact solution of the electrical ODE:
//
//     I_{k+1} = e^{-a} I_k + (1 - e^{-a}) (V_k - Ka w_k) / R,    a = R h / L,
//
// unconditionally stable (0 < e^{-a} < 1 for any h, including h >> L/R) and exact while w is
// constant.  L = 0 gives e^{-a} = 0: the algebraic current (V_k - Ka w_k) / R, the same
// formula's limit.  With Imax the current is clipped to [-Imax, Imax] (a current-limited drive).
//
// Which torque: compute() (inside mj_forward) applies KN I_{k+1}, the END-of-step current, as
// MuJoCo's built-in <dcmotor> does (it sets actearly): a voltage acts within the step it is
// applied in rather than one step later, the limit L -> 0 is continuous with the algebraic
// current, and the two actuators agree to rounding.  The start-of-step current would delay the
// torque by one step; the step average would need w over the step, which the mechanics has
// not computed yet.  The remaining error is the coupling through w held over the step, first
// order in h like MuJoCo's semi-implicit Euler.  advance() (after MuJoCo has integrated qvel
// and qpos, while actuator_velocity and ctrl still hold the step's values) stores the same
// I_{k+1} in the state.  After mj_step, the state current is therefore the one whose torque the
// step applied; a later mj_forward (without a step) previews the next step's torque.
//
// Integrators: written for Euler and implicitfast, where mj_forward runs once per step (RK4
// evaluates forces at intermediate stages and is not supported).  The plugin gives the
// implicit integrators no velocity derivative of its torque (MuJoCo has no such hook for
// plugins): implicitfast treats the motor's back-EMF damping explicitly, which is stable for
// h < 2 tau_m, tau_m = J R / (n^2 Ka KN) the electromechanical time constant (0.2 s here).

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include <mujoco/mujoco.h>

// configuration attributes, in the order MuJoCo stores them in mjModel.plugin_attr
enum { ATTR_L = 0, ATTR_R, ATTR_KA, ATTR_KN, ATTR_IMAX, NATTR };

// exported so that Python reads mjModel.plugin_attr in the same order (see __init__.py)
const char* const nh_mj_dcmotor_attributes[NATTR] = {"L", "R", "Ka", "KN", "Imax"};
const int nh_mj_dcmotor_nattribute = NATTR;

#define PLUGIN_NAME "nh_mj.dcmotor"

// configuration of one instance, read once in init()
typedef struct {
  int actuator;  // id of the actuator driven by this instance
  mjtNum L;      // inductance (H)
  mjtNum R;      // resistance (Ohm)
  mjtNum Ka;     // back-EMF constant (V s/rad)
  mjtNum KN;     // torque constant (N m/A)
  mjtNum Imax;   // current limit (A); 0: none
} DCMotor;


//---------------------------------- configuration -------------------------------------------------

// read attribute `attr` of an instance: 1 if present and a finite number (stored in *value),
// 0 if absent or empty, -1 (after a warning naming the attribute) if not a finite number
static int read_number(const mjModel* m, int instance, int attr, mjtNum* value) {
  const char* name = nh_mj_dcmotor_attributes[attr];
  const char* text = mj_getPluginConfig(m, instance, name);
  if (!text || !text[0]) {
    return 0;
  }
  char* end;
  double parsed = strtod(text, &end);
  while (*end == ' ' || *end == '\t' || *end == '\n') {
    end++;
  }
  if (end == text || *end || !isfinite(parsed)) {
    mju_warning(PLUGIN_NAME ": config key '%s' must be a finite number, got '%s'", name, text);
    return -1;
  }
  *value = parsed;
  return 1;
}

// read a required attribute that must be >= lower (or > lower if strict); 0 on success
static int read_required(const mjModel* m, int instance, int attr, mjtNum lower, int strict,
                         mjtNum* value) {
  const char* name = nh_mj_dcmotor_attributes[attr];
  int found = read_number(m, instance, attr, value);
  if (found < 0) {
    return -1;
  }
  if (!found) {
    mju_warning(PLUGIN_NAME ": config key '%s' is required", name);
    return -1;
  }
  if (strict ? !(*value > lower) : !(*value >= lower)) {
    mju_warning(PLUGIN_NAME ": config key '%s' must be %s %g, got %g",
                name, strict ? ">" : ">=", lower, *value);
    return -1;
  }
  return 0;
}

// the one actuator backed by an instance, or -1 (after a warning) if none or several
static int find_actuator(const mjModel* m, int instance) {
  int found = -1;
  for (int i = 0; i < m->nu; i++) {
    if (m->actuator_plugin[i] == instance) {
      if (found >= 0) {
        mju_warning(PLUGIN_NAME ": instance %d drives several actuators; "
                    "use one instance per motor", instance);
        return -1;
      }
      found = i;
    }
  }
  if (found < 0) {
    mju_warning(PLUGIN_NAME ": instance %d drives no actuator", instance);
  }
  return found;
}

// check the actuator is one this plugin implements: a single voltage on a hinge joint
static int check_actuator(const mjModel* m, int id) {
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, id);
  name = name ? name : "(unnamed)";
  int trntype = m->actuator_trntype[id];
  if ((trntype != mjTRN_JOINT && trntype != mjTRN_JOINTINPARENT) ||
      m->jnt_type[m->actuator_trnid[2*id]] != mjJNT_HINGE) {
    mju_warning(PLUGIN_NAME ": actuator '%s': attribute 'joint' must name a hinge joint", name);
    return -1;
  }
  if (m->actuator_dyntype[id] != mjDYN_NONE) {
    mju_warning(PLUGIN_NAME ": actuator '%s': attribute 'dyntype' must be none", name);
    return -1;
  }
  if (m->actuator_delay[id] != 0) {
    mju_warning(PLUGIN_NAME ": actuator '%s': attribute 'delay' is not supported", name);
    return -1;
  }
  return 0;
}

// parse and validate an instance's configuration; 0 on success
static int read_config(const mjModel* m, int instance, DCMotor* motor) {
  motor->actuator = find_actuator(m, instance);
  if (motor->actuator < 0 || check_actuator(m, motor->actuator)) {
    return -1;
  }
  if (read_required(m, instance, ATTR_L, 0, 0, &motor->L) ||
      read_required(m, instance, ATTR_R, 0, 1, &motor->R) ||
      read_required(m, instance, ATTR_KA, 0, 0, &motor->Ka) ||
      read_required(m, instance, ATTR_KN, 0, 0, &motor->KN)) {
    return -1;
  }
  motor->Imax = 0;
  int found = read_number(m, instance, ATTR_IMAX, &motor->Imax);
  if (found < 0) {
    return -1;
  }
  if (found && !(motor->Imax > 0)) {
    mju_warning(PLUGIN_NAME ": config key 'Imax' must be > 0, got %g", motor->Imax);
    return -1;
  }
  return 0;
}


//---------------------------------- physics -------------------------------------------------------

// terminal voltage: the actuator's control, clamped to ctrlrange as MuJoCo clamps controls
static mjtNum voltage(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_ctrladr[id];
  mjtNum V = d->ctrl[adr];
  if (m->actuator_ctrllimited[adr] && !mjDISABLED(mjDSBL_CLAMPCTRL)) {
    V = mju_clip(V, m->actuator_ctrlrange[2*adr], m->actuator_ctrlrange[2*adr + 1]);
  }
  return V;
}

// current limit of a current-limited drive
static mjtNum limit_current(const DCMotor* motor, mjtNum I) {
  return motor->Imax > 0 ? mju_clip(I, -motor->Imax, motor->Imax) : I;
}

// I_{k+1} from the state I_k, the step's voltage and the start-of-step shaft speed (header)
static mjtNum next_current(const mjModel* m, const mjData* d, int instance,
                           const DCMotor* motor) {
  mjtNum current = d->plugin_state[m->plugin_stateadr[instance]];
  mjtNum w = d->actuator_velocity[m->actuator_outadr[motor->actuator]];
  mjtNum target = (voltage(m, d, motor->actuator) - motor->Ka * w) / motor->R;
  // 1 - e^{-a}, accurate for a << 1; exactly 1 for L = 0
  mjtNum rise = motor->L > 0 ? -expm1(-motor->R * m->opt.timestep / motor->L) : 1;
  return limit_current(motor, current + (target - current) * rise);
}


//---------------------------------- callbacks -----------------------------------------------------

static int dcmotor_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return 1;  // the armature current I (A)
}

static int dcmotor_init(const mjModel* m, mjData* d, int instance) {
  DCMotor* motor = (DCMotor*)malloc(sizeof(DCMotor));
  if (!motor) {
    mju_warning(PLUGIN_NAME ": out of memory");
    return -1;
  }
  if (read_config(m, instance, motor)) {
    free(motor);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)motor;
  return 0;
}

static void dcmotor_destroy(mjData* d, int instance) {
  free((DCMotor*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void dcmotor_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data,
                          int instance) {
  (void)m;
  (void)plugin_data;
  (void)instance;
  plugin_state[0] = 0;  // motor at rest: no current
}

// actuator_force = KN I_{k+1}, the end-of-step current (see the header comment)
static void dcmotor_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const DCMotor* motor = (const DCMotor*)d->plugin_data[instance];
  d->actuator_force[m->actuator_outadr[motor->actuator]] =
      motor->KN * next_current(m, d, instance, motor);
}

// store I_{k+1}: the same inputs as in compute(), so the same value to the last bit
static void dcmotor_advance(const mjModel* m, mjData* d, int instance) {
  const DCMotor* motor = (const DCMotor*)d->plugin_data[instance];
  if (mjDISABLED(mjDSBL_ACTUATION)) {
    return;
  }
  d->plugin_state[m->plugin_stateadr[instance]] = next_current(m, d, instance, motor);
}


//---------------------------------- registration --------------------------------------------------

mjPLUGIN_LIB_INIT(nh_mj_dcmotor) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = PLUGIN_NAME;
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR;
  plugin.nattribute = NATTR;
  plugin.attributes = nh_mj_dcmotor_attributes;
  plugin.nstate = dcmotor_nstate;
  plugin.init = dcmotor_init;
  plugin.destroy = dcmotor_destroy;
  plugin.reset = dcmotor_reset;
  plugin.compute = dcmotor_compute;
  plugin.advance = dcmotor_advance;
  mjp_registerPlugin(&plugin);
}
