"""Independent continuous-time closed loop for the tests: plant (1)-(2) or
(15)-(2) with the controller (3a)/(3b) applied continuously (no sampling),
integrated by scipy with event location at every make and break of contact
and at every switch of the controller.
"""

import numpy as np
from scipy.integrate import solve_ivp

from fmu_switch.trajectory import trajectory_for


def continuous_closed_loop(scenario, t_eval, rtol=1e-10, atol=1e-13):
    """States at ``t_eval``: columns x, v (and x_t, v_t), plus F_e and F_c."""
    p = scenario
    M, b = p.manipulator.M, p.manipulator.b
    k_e, b_e = p.environment.k_e, p.environment.b_e
    c = p.controller
    traj = trajectory_for(p)
    wrist = p.wrist

    def refs(t):
        x_d, dx_d, ddx_d, F_d = traj(np.array([t]))
        return x_d[0], dx_d[0], ddx_d[0], F_d[0]

    def wall(xc, vc, in_contact):
        return k_e * xc + b_e * vc if in_contact else 0.0           # (2)

    def control(t, x, v, F_e, ctrl_contact):
        x_d, dx_d, ddx_d, F_d = refs(t)
        if ctrl_contact:
            return F_d + c.k_f * (F_d - F_e) - c.b_f * v               # (3b)
        return c.M_a * ddx_d + c.k_d * (dx_d - v) + c.k_p * (x_d - x)  # (3a)

    def rhs(t, s, plant_contact, ctrl_contact):
        if wrist is None:
            x, v = s
            F_e = wall(x, v, plant_contact)
            F_c = control(t, x, v, F_e, ctrl_contact)
            return [v, (F_c - b * v - F_e) / M]                          # (1)
        x, v, xt, vt = s
        F_e = wall(xt, vt, plant_contact)
        F_t = wrist.k_t * (x - xt) + wrist.b_t * (v - vt)                # (15c)
        F_c = control(t, x, v, F_e, ctrl_contact)
        return [v, (F_c - b * v - F_t) / M, vt, (F_t - F_e) / wrist.M_t]  # (15a), (15b)

    def gap_plant(t, s, *_):
        return s[0] if wrist is None else s[2]

    def gap_ctrl(t, s, *_):
        return s[0]

    gap_plant.terminal = gap_ctrl.terminal = True
    y = [p.initial.x0, p.initial.v0]
    if wrist is not None:
        y += [p.initial.x0 if p.initial.x_t0 is None else p.initial.x_t0,
              p.initial.v0 if p.initial.v_t0 is None else p.initial.v_t0]
    y = np.array(y, dtype=float)
    t, t_end = float(t_eval[0]), float(t_eval[-1])
    out_t, out_y = [], []
    side = lambda g, vel: g > 0.0 or (g == 0.0 and vel > 0.0)
    while t < t_end:
        pc = side(gap_plant(t, y), y[1] if wrist is None else y[3])
        cc = side(y[0], y[1])
        # the events only need to fire when the sign changes away from the current side
        sol = solve_ivp(rhs, (t, t_end), y, args=(pc, cc), events=[gap_plant, gap_ctrl],
                        method="Radau", rtol=rtol, atol=atol, dense_output=True)
        t_stop = sol.t[-1]
        mask = (t_eval >= t) & (t_eval <= t_stop)
        if mask.any():
            out_t.append(t_eval[mask])
            out_y.append(sol.sol(t_eval[mask]).T)
        if sol.status == 1:
            hit = [ev for ev in sol.t_events if len(ev)]
            t = min(float(ev[0]) for ev in hit)
            y = sol.sol(t)
            # step just past the event so the next segment starts in the new mode
            t_next = np.nextafter(t, np.inf)
            y = y + np.array(rhs(t, y, pc, cc)) * (t_next - t)
            for i in ([0] if wrist is None else [0, 2]):
                if abs(y[i]) < 1e-300:
                    y[i] = np.copysign(1e-300, y[i + 1])
            t = t_next
        else:
            t = t_end
    ts = np.concatenate(out_t)
    ys = np.concatenate(out_y)
    _, keep = np.unique(ts, return_index=True)
    return ts[keep], ys[keep]
