"""A second, structurally different test plant: brush-tire compact car with a cascaded SbW loop.

It exists for generality (no estimator setting may be tuned on one plant alone). Against
`roadsim.plant.VehiclePlant` it differs in every part:

- Tire: the brush (Fiala) model with a parabolic pressure distribution. μ sets only the peak
  D = μ F_z; the cornering stiffness C_α(F_z) and the contact half-length do not depend on μ.
  With λ = C_α |tan α| / (3 D): F_y = D (1 − (1 − λ)³), M_z = −D a_c λ (1 − λ)³ (sign of F_y)
  for λ < 1, full sliding beyond. The trail starts at a_c/3 and reaches 0 exactly at the peak.
- Lateral slip relaxation: each wheel's slip follows the kinematic slip with the relaxation
  length σ (a first-order lag with time constant σ/v).
- No wheel-spin states: rear-wheel drive; the drive force acts at the rear contact points and
  shrinks their lateral capacity on the friction ellipse. Wheel speeds are free rolling plus
  the rear drive slip F_x/C_κ.
- Load transfer through first-order roll and pitch lags (time constants `roll_time`,
  `pitch_time`) instead of the quasi-static transfer.
- Vehicle numbers of a compact car: 1,390 kg, wheelbase 2.60 m, CG height 0.56 m, a longer
  steering arm (rack ratio 6.5 rad/m, arm 0.154 m), larger caster and kingpin offsets.
- Steering controller: a cascade, P on δ → rack-speed set-point, PI on rack speed → force,
  with the set-point's rate as velocity feed-forward (the first plant uses one PID loop).
- Speed controller: PI on the drive force with a first-order powertrain lag.
- Integration: Heun (explicit, second order) in plain float arithmetic; no mode is stiff here
  (the rack is rigid, the tires are first-order lags slower than 1/(2 dt)).

The steer-by-wire hardware (motor, gearbox, pinion, rack: Table 1) is the estimator's, as a
supplier's unit fitted to another car; `estimator_parameters()` gives the FMU this car's
numbers. Sensors and I/O are those of the first plant (`roadsim.sensors`), so
`roadsim.driver.run_scenario` runs it unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..information import MU_EPS, SENSITIVITIES
from ..params import DerivedQuantities
from ..sensors import Sensors

# State vector indices.
VX, VY, R, XR, VR, SFL, SFR, SRL, SRR, DLAT, DLONG, FD = range(12)
N_STATE = 12


@dataclass(frozen=True)
class BrushParams(DerivedQuantities):
    """Every number of the brush plant (SI units)."""

    mass: float = 1390.0
    a: float = 1.02  # CG to front axle (front-heavy compact: 61 % on the front axle)
    b: float = 1.58
    h_cg: float = 0.56
    track: float = 1.50
    i_z: float = 2000.0  # ≈ 0.9·m·a·b
    wheel_radius: float = 0.31
    gravity: float = 9.81
    # Brush tire: cornering stiffness per wheel at the nominal load, C_α ∝ (F_z/F_zn)^0.8;
    # contact half-length a_c ∝ sqrt(F_z/F_zn) (trail a_c/3 = 25 mm at small slip).
    c_alpha: float = 62_000.0
    c_kappa: float = 1.6e5  # longitudinal slip stiffness per wheel (drive slip only)
    contact_half_length: float = 0.075
    relaxation_length: float = 0.45
    v_reg: float = 0.5  # slip regularisation speed [m/s]: the tire is a damper at standstill
    caster_trail: float = 0.028
    kingpin_jacking: float = 0.009  # weight-jacking arm [m]
    roll_front_share: float = 0.62
    roll_time: float = 0.08
    pitch_time: float = 0.10
    rolling_resistance: float = 0.010
    drag_area: float = 0.62
    air_density: float = 1.2
    # Steer-by-wire: Table 1 hardware, this car's rack ratio.
    rack_to_wheel: float = 6.5
    j_m: float = 0.00085
    b_m: float = 0.00022
    k_m: float = 20_000.0
    g_m: float = 16.5
    r_p: float = 0.0078
    m_r: float = 2.25
    b_r: float = 651.0
    motor_torque_max: float = 12.0
    # Cascade: position loop [1/s], velocity loop bandwidth [rad/s], velocity integral corner [1/s].
    pos_gain: float = 30.0
    vel_bandwidth: float = 150.0
    vel_integral: float = 25.0
    vel_filter: float = 0.003  # rack-speed estimate filter [s]
    steer_rate_max: float = 0.6  # reference slew rate of δ [rad/s]
    # Speed PI [1/s, 1/s²] (times m), powertrain lag [s], drive force limit [N].
    speed_kp: float = 1.5
    speed_ki: float = 0.6
    drive_lag: float = 0.05
    drive_force_max: float = 9000.0
    # Share of a negative (braking) force on the front axle; a driving force acts at the rear.
    brake_front_share: float = 0.7


def brush_lateral(c_alpha: float, d: float, a_c: float, tan_alpha: float):
    """(F_y, M_z) of the brush tire with peak D at slip tan α = −v_lat/|v_long| (F_y along it)."""
    if d <= 1e-9:
        return 0.0, 0.0
    lam = c_alpha * abs(tan_alpha) / (3.0 * d)
    sign = 1.0 if tan_alpha >= 0.0 else -1.0
    if lam >= 1.0:
        return sign * d, 0.0
    q = 1.0 - lam
    fy = sign * d * (1.0 - q * q * q)
    return fy, -sign * d * a_c * lam * q * q * q


class BrushPlant:
    """The plant (driver protocol: reset, sensors, step, truth) plus the calibration capabilities
    `name`, `wheelbase`, `hold_speed` and `estimator_parameters` (roadsim.calibration.protocol)."""

    name = "roadsim.plants.brush (compact car, brush tire, cascaded SbW)"

    def __init__(self, params: BrushParams | None = None, name: str | None = None):
        self.p = params or BrushParams()
        if name:
            self.name = name
        self._kp, self._ki = self.p.speed_kp, self.p.speed_ki

    # --- calibration capabilities ---
    @property
    def wheelbase(self) -> float:
        return self.p.wheelbase

    def hold_speed(self, bandwidth: float) -> None:
        """Speed loop at `bandwidth` [1/s] (critically damped PI, a dynamometer-like hold)."""
        self._kp, self._ki = 2.0 * bandwidth, bandwidth * bandwidth

    def estimator_parameters(self) -> dict:
        p = self.p
        return {
            "vehicleMass": p.mass, "cgToFrontAxle": p.a, "cgToRearAxle": p.b, "cgHeight": p.h_cg,
            "trackWidth": p.track, "wheelRadius": p.wheel_radius, "corneringStiffness": p.c_alpha,
            "longitudinalStiffness": p.c_kappa, "yawInertia": p.i_z, "gravity": p.gravity,
            "motorInertia": p.j_m, "motorDamping": p.b_m, "shaftStiffness": p.k_m,
            "gearboxRatio": p.g_m, "pinionRadius": p.r_p, "rackMass": p.m_r, "rackDamping": p.b_r,
            "rackToWheelRatio": p.rack_to_wheel,
        }

    # --- driver protocol ---
    def reset(self, scenario, dt: float = 1e-3) -> None:
        self.sc = scenario
        self.t = 0.0
        v = scenario.set_speed(0.0)
        x = [0.0] * N_STATE
        x[VX] = v
        x[FD] = self._resistance(v)
        self.x = x
        self.sens = Sensors(scenario.preset, scenario.seed)
        self.sens.reset(dt)
        self.mu = self._mu(0.0)
        self.delta_cmd = scenario.delta(0.0)
        # Controller states.
        self.ref = 0.0
        self.x_prev = 0.0
        self.v_filt = 0.0
        self.vel_int = 0.0
        self.spd_int = 0.0
        self.t_motor = 0.0
        self.f_cmd = x[FD]
        self._meas = None
        self._xdot = self._derivative(x)

    def sensors(self) -> dict:
        self._meas = self.sens.measure(self._clean())
        return self._meas

    def step(self, dt: float) -> None:
        meas = self._meas if self._meas is not None else self.sensors()
        self._meas = None
        p, sc = self.p, self.sc
        self.delta_cmd = sc.delta(self.t)
        t_motor = self._steer(self.delta_cmd, meas["rackPosition"], dt)
        f_cmd = self._speed(sc.set_speed(self.t), self.x[VX], dt, sc.set_acceleration(self.t))
        mu = self._mu(self.t)
        x = self.x
        # ẋ at this state is known from the last step except for the two inputs, which enter
        # linearly (motor torque on the rack, force command on the powertrain lag).
        k1 = list(self._xdot)
        k1[VR] += (t_motor - self.t_motor) * p.rack_gain / p.rack_mass_eq
        k1[FD] += (f_cmd - self.f_cmd) / p.drive_lag
        self.t_motor, self.f_cmd = t_motor, f_cmd
        if mu != self.mu:
            self.mu = mu
            k1 = self._derivative(x)
        x1 = [xi + dt * ki for xi, ki in zip(x, k1)]
        k2 = self._derivative(x1)
        self.x = [xi + 0.5 * dt * (a + b) for xi, a, b in zip(x, k1, k2)]
        self.t += dt
        self._xdot = self._derivative(self.x)  # and the outputs at the new state

    def truth(self) -> dict:
        x, o = self.x, self.out
        return {
            "time": self.t, "mu": sum(self.mu) / 4.0,
            "muFL": self.mu[0], "muFR": self.mu[1], "muRL": self.mu[2], "muRR": self.mu[3],
            "delta": o["delta"], "deltaCommand": self.delta_cmd,
            "vx": x[VX], "vy": x[VY], "yawRate": x[R], "yawAcc": o["r_dot"],
            "beta": o["beta"], "ax": o["ax"], "ay": o["ay"],
            "rackPosition": x[XR], "rackVelocity": x[VR], "motorAngle": o["theta_m"],
            "motorTorque": self.t_motor, "rackForce": o["f_rack"],
            "fzFL": o["fz"][0], "fzFR": o["fz"][1], "fzRL": o["fz"][2], "fzRR": o["fz"][3],
            "utilFL": o["util"][0], "utilFR": o["util"][1], "utilRL": o["util"][2], "utilRR": o["util"][3],
            "utilMax": max(o["util"]),
        }

    def mu_sensitivity(self) -> dict:
        """∂/∂μ of (a_x, a_y, ṙ, F_e) at the current state (the `roadsim.plant` protocol's
        optional method): every wheel's μ ± `MU_EPS`, the state held, so the relaxed slips (the
        tire's true slip) and the lagged loads are the true ones."""
        out, keep = [], self.out
        for sign in (1.0, -1.0):
            dx = self._derivative(self.x, [m + sign * MU_EPS for m in self.mu])
            o = self.out
            out.append((o["ax"], o["ay"], dx[R], o["f_rack"]))
        self.out = keep
        return {k: (p - m) / (2.0 * MU_EPS) for k, p, m in zip(SENSITIVITIES, *out)}

    # --- internals ---
    def _mu(self, t: float) -> list:
        m = self.sc.mu(t)
        try:
            return [float(v) for v in m] if len(m) == 4 else [float(m[0])] * 4
        except TypeError:
            return [float(m)] * 4

    def _resistance(self, v: float) -> float:
        p = self.p
        return (0.5 * p.air_density * p.drag_area * v * abs(v)
                + p.rolling_resistance * p.mass * p.gravity * math.tanh(v / 0.5))

    def _steer(self, delta_ref: float, x_meas: float, dt: float) -> float:
        """Cascade: δ reference slew-limited, P position loop → rack speed, PI speed loop → force."""
        p = self.p
        v_raw = (x_meas - self.x_prev) / dt
        self.x_prev = x_meas
        self.v_filt += (v_raw - self.v_filt) * dt / (p.vel_filter + dt)
        step = max(-p.steer_rate_max * dt, min(p.steer_rate_max * dt, delta_ref - self.ref))
        self.ref += step
        x_ref = self.ref / p.rack_to_wheel
        v_ref = p.pos_gain * (x_ref - x_meas) + step / dt / p.rack_to_wheel
        err = v_ref - self.v_filt
        gain = p.rack_mass_eq * p.vel_bandwidth
        force = gain * (err + p.vel_integral * self.vel_int) + p.rack_damping_eq * v_ref
        torque = force / p.rack_gain
        limit = p.motor_torque_max
        if abs(torque) < limit or (torque > 0.0) != (err > 0.0):
            self.vel_int += err * dt
        return max(-limit, min(limit, torque))

    def _speed(self, v_set: float, v: float, dt: float, a_set: float = 0.0) -> float:
        p = self.p
        err = v_set - v
        force = self._resistance(v_set) + p.mass * (self._kp * err + self._ki * self.spd_int)
        if a_set:  # a changing set speed: its rate fed forward
            force += p.mass * a_set
        if abs(force) < p.drive_force_max or (force > 0.0) != (err > 0.0):
            self.spd_int += err * dt
        return max(-p.drive_force_max, min(p.drive_force_max, force))

    def _axle_forces(self, fd: float) -> tuple[float, float]:
        """(front, rear) longitudinal force per wheel [N] of the total force `fd`: a driving force
        at the rear wheels, a braking one split by `brake_front_share`."""
        if fd >= 0.0:
            return 0.0, 0.5 * fd
        share = self.p.brake_front_share
        return 0.5 * share * fd, 0.5 * (1.0 - share) * fd

    def _derivative(self, x: list, mu: list | None = None) -> list:
        """ẋ at state x with the held inputs (and road μ `mu`, default the held one); the
        outputs of that state go to self.out."""
        p = self.p
        mu = self.mu if mu is None else mu
        vx, vy, r, xr, vr = x[VX], x[VY], x[R], x[XR], x[VR]
        delta = p.rack_to_wheel * xr
        cd, sd = math.cos(delta), math.sin(delta)
        half = 0.5 * p.track
        fzs_f = p.mass * p.gravity * p.b / (2.0 * p.wheelbase)
        fzs_r = p.mass * p.gravity * p.a / (2.0 * p.wheelbase)
        dlat, dlong = x[DLAT], x[DLONG]
        kf = p.roll_front_share
        fz = [max(fzs_f - dlong - kf * dlat, 0.0), max(fzs_f - dlong + kf * dlat, 0.0),
              max(fzs_r + dlong - (1.0 - kf) * dlat, 0.0), max(fzs_r + dlong + (1.0 - kf) * dlat, 0.0)]
        fd = x[FD]
        fx_front, fx_rear = self._axle_forces(fd)
        px = (p.a, p.a, -p.b, -p.b)
        py = (half, -half, half, -half)
        dx = [0.0] * N_STATE
        sum_x = -0.5 * p.air_density * p.drag_area * vx * abs(vx)
        sum_y = 0.0
        mom = 0.0
        m_kp = 0.0
        util = [0.0] * 4
        alpha = [0.0] * 4
        v_wheel = [0.0] * 4
        fzn = p.nominal_load
        for i in range(4):
            vwx = vx - r * py[i]
            vwy = vy + r * px[i]
            if i < 2:
                v_long = vwx * cd + vwy * sd
                v_lat = -vwx * sd + vwy * cd
            else:
                v_long, v_lat = vwx, vwy
            v_wheel[i] = v_long
            v_ref = max(abs(v_long), p.v_reg)
            # Relaxation: the slip state follows the kinematic slip with time constant σ/v.
            dx[SFL + i] = (-v_lat / v_ref - x[SFL + i]) * v_ref / p.relaxation_length
            load = fz[i] / fzn
            d = mu[i] * fz[i]
            fx = 0.0
            if i >= 2:
                fx, d = _friction_ellipse(fx_rear, d)
            elif fx_front:
                fx, d = _friction_ellipse(fx_front, d)
            c_a = p.c_alpha * load**0.8 if load > 0.0 else 0.0
            fy, mz = brush_lateral(c_a, d, p.contact_half_length * math.sqrt(load), x[SFL + i])
            alpha[i] = x[SFL + i]
            util[i] = math.hypot(fx, fy) / max(mu[i] * fz[i], 1e-9)
            if i < 2:
                fX, fY = fx * cd - fy * sd, fx * sd + fy * cd
                m_kp += -mz + p.caster_trail * fy + p.kingpin_jacking * fz[i] * sd
            else:
                fX, fY = fx, fy
            sum_x += fX
            sum_y += fY
            mom += px[i] * fY - py[i] * fX
        ax = sum_x / p.mass
        ay = sum_y / p.mass
        f_rack = p.rack_to_wheel * m_kp
        dx[VX] = ax + r * vy
        dx[VY] = ay - r * vx
        dx[R] = mom / p.i_z
        dx[XR] = vr
        dx[VR] = (self.t_motor * p.rack_gain - p.rack_damping_eq * vr - f_rack) / p.rack_mass_eq
        dx[DLAT] = (p.mass * ay * p.h_cg / p.track - dlat) / p.roll_time
        dx[DLONG] = (p.mass * ax * p.h_cg / (2.0 * p.wheelbase) - dlong) / p.pitch_time
        dx[FD] = (self.f_cmd - fd) / p.drive_lag
        # Motor angle: rigid rack + static shaft twist (as in the first plant's quasi-static shaft).
        twist = (p.m_r * dx[VR] + p.b_r * vr + f_rack) / p.rack_gain / p.k_m
        self.out = {
            "delta": delta, "ax": ax, "ay": ay, "r_dot": dx[R], "f_rack": f_rack, "fz": fz,
            "util": util, "alpha": alpha, "fx_front": fx_front, "fx_rear": fx_rear, "v_wheel": v_wheel,
            "beta": math.atan2(vy, max(abs(vx), 1e-3)), "theta_m": p.rack_gain * xr + twist,
        }
        return dx

    def _clean(self) -> dict:
        p, x, o = self.p, self.x, self.out
        vx, r, vw = x[VX], x[R], o["v_wheel"]
        slip = 1.0 + o["fx_rear"] / p.c_kappa
        w = [vw[0] / p.wheel_radius, vw[1] / p.wheel_radius,
             vw[2] * slip / p.wheel_radius, vw[3] * slip / p.wheel_radius]
        if o["fx_front"]:  # braking: the front wheels slip too
            front = 1.0 + o["fx_front"] / p.c_kappa
            w[0], w[1] = w[0] * front, w[1] * front
        return {
            "frontWheelAngle": o["delta"], "vehicleSpeed": vx,
            "longitudinalAcceleration": o["ax"], "lateralAcceleration": o["ay"],
            "yawRate": r, "sideslipAngle": o["beta"],
            "wheelSpeedFL": w[0], "wheelSpeedFR": w[1], "wheelSpeedRL": w[2], "wheelSpeedRR": w[3],
            "motorAngle": o["theta_m"], "rackPosition": x[XR], "motorTorque": self.t_motor,
        }


def _friction_ellipse(fx: float, d: float) -> tuple[float, float]:
    """A wheel's longitudinal force limited to its peak D, and the lateral peak D it leaves on
    the friction ellipse (at least 5 % of D)."""
    fx = max(-d, min(d, fx))
    return fx, math.sqrt(max(d * d - fx * fx, (0.05 * d) ** 2))


def make(**overrides) -> BrushPlant:
    """Factory for `--plant roadsim.plants.brush:make` (keyword overrides of BrushParams)."""
    return BrushPlant(replace(BrushParams(), **overrides))


# The third campaign vehicle (roadsim.robustness, evaluation half): the brush plant as a heavier
# SUV-like car. Mass +30 %, cornering stiffness −20 %, a slower steering ratio (5.6 rad/m:
# steering arm 0.179 m instead of 0.154 m); I_z ≈ 0.9·m·a·b as before; all else (geometry,
# the tires' shape, SbW hardware, controllers) the compact car's.
SUV = BrushParams(mass=1810.0, i_z=2630.0, c_alpha=49_600.0, rack_to_wheel=5.6)
SUV_NAME = "roadsim.plants.brush:make_suv (SUV-like: brush tire, 1,810 kg, 5.6 rad/m)"


def make_suv(**overrides) -> BrushPlant:
    """Factory of the SUV variant, `--plant roadsim.plants.brush:make_suv` (overrides of `SUV`)."""
    return BrushPlant(replace(SUV, **overrides), SUV_NAME)
