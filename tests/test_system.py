"""ffdock.system: the docking system's right-hand side against an independent oracle, and its layout.

The oracle (:func:`oracle_rhs`) is written here from the equations, not from
ffdock's code: Pinocchio's M, h and the tips' Jacobians (``pinocchio`` called
directly), the contact laws typed from readings, section 2 (and Hunt and
Crossley's), Eqs 14-15, Eqs 16-19, Eqs 12-13 for the foundation, and the closed
loop of readings, section 3 assembled as one (nv + n_arms (nf + d))-square system
and solved whole by LU. The simulator eliminates the robot's rows by a Cholesky
factorisation of M and solves the efforts' Schur complement (ffdock._impedance):
two backward-stable solves of one system, so they agree to round-off times its
condition number, not bit for bit.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import make_interp_spline

import ffdock
from ffdock import dynamics as dy
from ffdock.columns import csv_columns
from ffdock.hybrid import SWITCH_HYSTERESIS
from ffdock.scenario import RobotSpec, load_scenario
from ffdock.simulate import simulate
from ffdock.system import DockingSystem

ROOT = Path(__file__).resolve().parents[1]
EPS = np.finfo(float).eps
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: Two backward-stable solves of one linear system differ by about eps times its condition
#: number (infinity norm, relative to the solution's size); this many times that, for the
#: sums of up to nv + 10 rounded terms on each side.
ROUNDING = 100.0


def rot(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


# --------------------------------------------------------------------------- the oracle


def normal_law(contact, delta, delta_dot):
    """The normal force (N) of the scenario's contact law, typed (readings, section 2)."""
    if contact.law == "paper":  # F = max(0, K_g delta + R_g delta_dot)
        return max(0.0, contact.K_g * delta + contact.R_g * delta_dot)
    # Hunt and Crossley: F = max(0, K delta^n + lambda delta^n delta_dot), sign-continued.
    a = abs(delta) ** contact.n
    return max(0.0, math.copysign(contact.K * a, delta) + contact.lam * a * delta_dot)


def tip_kinematics(system, x):
    """Pinocchio at x: M, h, the tips' positions, Jacobians and their time variation (LWA, v)."""
    robot = system.robot
    model, data, nv = robot.model, robot.model.createData(), robot.nv
    q, v = dy.configuration(robot, x[:nv]), x[nv : 2 * nv]
    pin.computeAllTerms(model, data, q, v)
    pin.updateFramePlacements(model, data)
    M = np.triu(data.M) + np.triu(data.M, 1).T
    J = [pin.getFrameJacobian(model, data, f, LWA)[:2] for f in robot.tip_frames]
    dJ = [pin.getFrameJacobianTimeVariation(model, data, f, LWA)[:2] for f in robot.tip_frames]
    tips = [data.oMf[f].translation[:2].copy() for f in robot.tip_frames]
    return M, data.nle.copy(), tips, J, dJ, data.oMi[1].translation[:2].copy()


def oracle_rhs(system, t, x, mode):
    """The state derivative from the equations (module docstring), and the closed loop's matrix."""
    sc, robot, n = system.scenario, system.robot, system.n_arms
    nv, nb, nf, d = robot.nv, robot.nb, 3, 2
    M, h, tips, J, dJ, base = tip_kinematics(system, x)
    v = x[nv : 2 * nv]
    obj = system.part("object").states.start
    pose, twist = x[obj : obj + 3], x[obj + 3 : obj + 6]
    dx = np.zeros(system.size)
    # Contacts: the tips against their faces (readings, section 2), forces on the tips.
    forces, gammas, arms, corrections = [], [], [], []
    for k in range(n):
        face = system.faces[k]
        nrm = rot(pose[2]) @ np.array(face.normal)  # outward normal, world
        tan = np.array([-nrm[1], nrm[0]])  # t = z x n
        r, w = tips[k] - pose[:2], J[k] @ v - twist[:2]
        delta, s = face.offset - r @ nrm, r @ tan - face.anchor
        delta_dot = -(w @ nrm) - twist[2] * (r @ tan)  # d n/dt = omega t
        s_dot = w @ tan - twist[2] * (r @ nrm)  # d t/dt = -omega n
        active = mode[system.mode_index("contact", k, "in_contact")]
        cp, st = sc.contact, system.part("contact", k).states.start
        s = s - x[st + 1]  # the pad anchored at the state a, where the tip touched
        F = normal_law(sc.contact, delta, delta_dot) if active else 0.0
        F_t = -(sc.contact.K_p * s + sc.contact.R_p * s_dot) if active else 0.0
        pad_rate = s_dot
        if not active:
            # The gripper's end free at compression x_f (a state): K_g x_f + R_g x_f' = 0, or
            # K x_f^n + lambda x_f^n x_f' = 0 (x_f' = -K / lambda while x_f > 0); its damper
            # dissipates the spring's power -spring(x_f) x_f'.
            x_f = x[st + 2]
            if cp.law == "paper":
                spring_f, rate_f = cp.K_g * x_f, -cp.K_g * x_f / cp.R_g
            else:
                spring_f = math.copysign(cp.K * abs(x_f) ** cp.n, x_f)
                rate_f = -cp.K / cp.lam if x_f > 0 else 0.0
            dx[st + 2], dx[st] = rate_f, -spring_f * rate_f
        if sc.contact.tangential == "coulomb":
            # The pad in series with a Coulomb slider at the anchor a: s_pad = s - a;
            # sticking F_t = -(K_p s_pad + R_p s_dot), a fixed; slipping along d = +-1,
            # F_t = -mu_k F d and the pad carries it: K_p s_pad + R_p (s_dot - a_dot) = mu_k F d.
            d_s = (
                mode[system.mode_index("contact", k, "slip_forward")]
                - mode[system.mode_index("contact", k, "slip_back")]
            )
            a_dot = 0.0
            if active and d_s:
                F_t = -cp.mu_k * F * d_s
                a_dot = s_dot + (cp.K_p * s - cp.mu_k * F * d_s) / cp.R_p
            elif active:
                F_t = -(cp.K_p * s + cp.R_p * s_dot)
            pad_rate = s_dot - a_dot
            dx[st + 1] = a_dot  # the anchor slides with the slider
            dx[st + 3] = d_s * a_dot  # the slip distance
            dx[st + 4] = cp.mu_k * F * d_s * a_dot  # the friction's dissipation
        forces.append(F * nrm + F_t * tan)
        # The sensor: ideal, or the first-order lag tau F_s_dot = F - F_s.
        sensor = system.part("sensor", k)
        if sc.sensor.tau > 0:
            F_s = x[sensor.states.start]
            dx[sensor.states.start] = (F - F_s) / sc.sensor.tau
        else:
            F_s = F
        # Each arm's set-point F_lim is its share of the grasp's squeeze (tests/test_squeeze.py).
        fl, lim = sc.force_limit, system.part("force_limit", k)
        fl = dataclasses.replace(fl, F_lim=float(system.grasp.set_points[k]))
        Y, swi = x[lim.states.start], mode[lim.modes.start]
        if fl.law == "force_tracking":
            # v_corr = c V tanh((F_d - F_s) / (R_A V)) along the grasp normal, T_s c_dot = 1 - c;
            # a_corr its rate with the sensed force's rate the sensor knows: (F - F_s) / tau
            # with a lag, 0 for the ideal sensor. gamma = 1.
            V, c = fl.v_max, x[lim.states.start]
            th = math.tanh((fl.F_d - F_s) / (fl.R_A * V))
            c_dot = (1.0 - c) / fl.T_s
            known_rate = (F - F_s) / sc.sensor.tau if sc.sensor.tau > 0 else 0.0
            gammas.append(1.0)
            corrections.append((c * V * th, c_dot * V * th - c * (1 - th**2) * known_rate / fl.R_A))
            dx[lim.states.start] = c_dot
        else:
            # Eqs 14-15, the paper's force-limit law, on the sensed force.
            gammas.append(1.0 - swi * (fl.K_ini + fl.K_GP * (F_s - fl.F_lim) + fl.K_GI * Y))
            corrections.append((0.0, 0.0))
            dx[lim.states.start] = swi * (-(fl.K_tau / fl.R_tau) * Y + (F_s - fl.F_lim))
        # The contact's book: its dissipation (F - dV_n/d delta) delta_dot + R_p s_dot^2.
        if active:
            spring = (
                sc.contact.K_g * delta
                if sc.contact.law == "paper"
                else math.copysign(sc.contact.K * abs(delta) ** sc.contact.n, delta)
            )
            dx[system.part("contact", k).states.start] = (F - spring) * delta_dot + (
                sc.contact.R_p * pad_rate**2
            )
        arms.append((nrm, tan, r, w, delta, delta_dot, active, F, F_s, swi))
    # The path: Eqs 16-19, or the waypoints carried rigidly; each arm's grasp normal.
    tr = sc.trajectory
    normals, normal_dots = list(system.squeeze), [np.zeros(2)] * n
    if mode[0] == 0:
        v_ref, a_ref = [tr.A * sq for sq in system.squeeze], [np.zeros(2)] * n
    elif sc.path.law == "waypoints":
        v_ref, a_ref, normals, normal_dots = waypoint_references(system, t, x)
    else:
        w_, tau = math.pi / (tr.t_end - tr.t0), t - tr.t0
        c_, s_ = math.cos(w_ * tau), math.sin(w_ * tau)
        v_ref = [tr.R * np.array([c_, s_])] * n
        a_ref = [tr.R * w_ * np.array([-s_, c_])] * n
    # The force-limit law's correction of each reference, along the arm's grasp normal:
    # v_ref + v_corr n, its rate a_corr n + v_corr n_dot.
    v_ref = [v_ref[k] + corrections[k][0] * normals[k] for k in range(n)]
    a_ref = [
        a_ref[k] + corrections[k][1] * normals[k] + corrections[k][0] * normal_dots[k]
        for k in range(n)
    ]
    tau_wheel = attitude_torque(system, x, mode, dx)  # the wheel's motor, on its joint
    transpose = sc.controller.law == "jacobian_transpose"
    if transpose:
        # tau = J*^T (K_p z + K_d (v_ref - v)) per arm, J* = J_theta - J_b M_bb^-1 M_b,theta
        # (Umetani and Yoshida), z = x_ref - x; then M v_dot = -h + J^T f + [0; tau].
        ct = sc.controller
        tau, task = np.zeros(nv), []
        for k in range(n):
            off = system.part("controller", k).states.start
            v_k = J[k] @ v
            F_k = ct.K_p * x[off : off + 2] + ct.K_d * (v_ref[k] - v_k)
            J_star = J[k][:, nb:] - J[k][:, :nb] @ np.linalg.solve(M[:nb, :nb], M[:nb, nb:])
            # only the arms' joints are the law's: a momentum wheel's column is not driven
            arm_joints = np.zeros(nv - nb, dtype=bool)
            arm_joints[np.concatenate(robot.arm_dofs) - nb] = True
            J_star[:, ~arm_joints] = 0.0
            tau[nb:] += J_star.T @ F_k
            dx[off : off + 2] = v_ref[k] - v_k
            task.append((F_k, J_star, v_k))
        A = M
        y = np.linalg.solve(M, -h + sum(J[k].T @ forces[k] for k in range(n)) + tau + tau_wheel)
        dx[:2] = rot(x[2]) @ v[:2]
        dx[2:nv] = v[2:]
        dx[nv : 2 * nv] = y
    else:
        # The closed loop: unknowns [v_dot, q_f_ddot (each arm), nu = -mu u (each arm)].
        ct, fd = sc.controller, sc.foundation
        MF = np.diag([fd.M_f, fd.M_f, fd.I_f])
        ny = nv + n * (nf + d)
        A, b = np.zeros((ny, ny)), np.zeros(ny)
        A[:nv, :nv] = M
        b[:nv] = -h + sum(J[k].T @ forces[k] for k in range(n)) + tau_wheel
        scale = np.ones(nv)
        scale[:nb] = ct.alpha
        e = []
        for k in range(n):
            yq = slice(nv + k * nf, nv + (k + 1) * nf)
            yu = slice(nv + n * nf + k * d, nv + n * nf + (k + 1) * d)
            off = system.part("controller", k).states.start
            q_f, q_f_dot, z = x[off : off + 3], x[off + 3 : off + 6], x[off + 6 : off + 8]
            # Eqs 12-13: the lever from the base to the tip, turned by phi_f - phi.
            rho = rot(q_f[2] - x[2]) @ (tips[k] - base)
            J_f = np.array([[1.0, 0.0, -rho[1]], [0.0, 1.0, rho[0]]])
            joints = rot(q_f[2] - x[2]) @ (J[k][:, nb:] @ v[nb:])  # the joints' share of the tip
            rho_dot = q_f_dot[2] * np.array([-rho[1], rho[0]]) + joints
            drift = q_f_dot[2] * np.array([-rho_dot[1], rho_dot[0]])  # d(J_f)/dt q_f_dot
            n_k, n_dot = normals[k], normal_dots[k]
            P = np.outer(n_k, n_k)
            P_dot = np.outer(n_dot, n_k) + np.outer(n_k, n_dot)  # a turning normal's
            g1 = 1.0 - gammas[k]
            A_m, A_m_dot = J[k] * scale, dJ[k] * scale
            e.append(v_ref[k] - A_m @ v - g1 * P @ (J_f @ q_f_dot))
            A[nb:nv, yu] = J[k][:, nb:].T  # the joints take tau = J_theta^T (mu u) = -J_theta^T nu
            A[yq, yq] = MF
            A[yq, yu] = (ct.beta / ct.mu) * J_f.T
            b[yq] = -fd.K_f * q_f - fd.R_f * q_f_dot
            A[yu, :nv] = ct.M_c * A_m
            A[yu, yq] = ct.M_c * g1 * P @ J_f
            A[yu, yu] = -np.eye(d) / ct.mu
            b[yu] = (
                ct.M_c * (a_ref[k] - A_m_dot @ v - g1 * (P @ drift + P_dot @ (J_f @ q_f_dot)))
                + ct.R_c * e[k]
                + ct.K_c * z
            )
        y = np.linalg.solve(A, b)
        dx[:2] = rot(x[2]) @ v[:2]  # planar root: (x, y) rate from the base-frame velocity
        dx[2:nv] = v[2:]
        dx[nv : 2 * nv] = y[:nv]
        for k in range(n):
            off = system.part("controller", k).states.start
            dx[off : off + 3] = x[off + 3 : off + 6]
            dx[off + 3 : off + 6] = y[nv + k * nf : nv + (k + 1) * nf]
            dx[off + 6 : off + 8] = e[k]
    # The object receives the opposite of each tip force, at the tip (Newton's third law).
    op = sc.object
    dx[obj : obj + 3] = twist
    dx[obj + 3 : obj + 5] = -sum(forces) / op.mass
    dx[obj + 5] = -sum(cross(tips[k] - pose[:2], forces[k]) for k in range(n)) / op.inertia
    # The energy books (ffdock.result's module docstring, derived in ffdock._impedance).
    v_dot, acc = y[:nv], dx[obj + 3 : obj + 6]
    for k in range(n):
        nrm, tan, r, w, delta, delta_dot, active, F, F_s, swi = arms[k]
        # The force's true rate: delta_ddot from the tip's and the object's accelerations.
        w_dot = J[k] @ v_dot + dJ[k] @ v - acc[:2]
        delta_ddot = -(w_dot @ nrm) - 2 * twist[2] * (w @ tan) - acc[2] * (r @ tan)
        delta_ddot += twist[2] ** 2 * (r @ nrm)
        if not active or F <= 0.0:
            F_dot = 0.0
        elif sc.contact.law == "paper":
            F_dot = sc.contact.K_g * delta_dot + sc.contact.R_g * delta_ddot
        else:
            K, n_, lam = sc.contact.K, sc.contact.n, sc.contact.lam
            F_dot = K * n_ * abs(delta) ** (n_ - 1) * delta_dot + lam * (
                n_ * abs(delta) ** (n_ - 1) * math.copysign(1.0, delta) * delta_dot**2
                + abs(delta) ** n_ * delta_ddot
            )
        lim, sensor = system.part("force_limit", k), system.part("sensor", k)
        F_s_dot = (F - F_s) / sc.sensor.tau if sc.sensor.tau > 0 else F_dot
        if transpose:  # the books: the actuators' power F . (J* theta_dot), the ports', K_d's
            F_k, J_star, v_k = task[k]
            off = system.part("controller", k).states.start
            e_k = v_ref[k] - v_k
            books = [F_k @ (J_star @ v[nb:]), F_k @ v_ref[k], F_k @ v_k, ct.K_d * e_k @ e_k]
            dx[off + 2 : off + 6] = books
            continue
        fl = dataclasses.replace(sc.force_limit, F_lim=float(system.grasp.set_points[k]))
        if fl.law == "force_tracking":
            # the correction's true rate, with the sensed force's true rate
            V, c = fl.v_max, x[lim.states.start]
            th = math.tanh((fl.F_d - F_s) / (fl.R_A * V))
            gamma_dot = 0.0
            v_corr_dot = dx[lim.states.start] * V * th - c * (1 - th**2) * F_s_dot / fl.R_A
        else:
            gamma_dot = -swi * (fl.K_GP * F_s_dot + fl.K_GI * dx[lim.states.start])
            v_corr_dot = 0.0
        a_corr = corrections[k][1]
        off = system.part("controller", k).states.start
        q_f, q_f_dot = x[off : off + 3], x[off + 3 : off + 6]
        rho = rot(q_f[2] - x[2]) @ (tips[k] - base)
        v_tf = np.array([[1.0, 0.0, -rho[1]], [0.0, 1.0, rho[0]]]) @ q_f_dot
        u = -y[nv + n * nf + k * d : nv + n * nf + (k + 1) * d] / ct.mu
        n_k, g1 = normals[k], 1.0 - gammas[k]
        books = [
            ct.mu * u @ (J[k][:, nb:] @ v[nb:]),  # the actuators' power on the robot
            u @ v_ref[k],  # in through the reference port
            u @ ((J[k] * scale) @ v),  # out through the measurement port, u . v_m
            ct.beta * u @ v_tf,  # into the foundation by its drive
            g1 * (u @ n_k) * (n_k @ v_tf),  # out of the error's junction by the feedback
            # the law's, into M_c: gamma's rate, and the correction's true rate beyond a_corr
            ct.M_c * (n_k @ e[k]) * (gamma_dot * (n_k @ v_tf) + v_corr_dot - a_corr),
            ct.R_c * e[k] @ e[k],
            fd.R_f * q_f_dot @ q_f_dot,
        ]
        dx[off + 8 : off + 16] = books
    return dx, A


def attitude_torque(system, x, mode, dx):
    """The momentum wheel's motor torque as generalised forces (nv,), typed from
    ffdock.attitude's law; writes the motor's power into ``dx`` (its work's rate).

    ``tau_c = K_d phi_dot + P(e)``, ``e = phi - phi_0``, with ``K_p = I_0 omega_n^2``,
    ``K_d = 2 zeta omega_n I_0``, ``I_0`` the composite inertia about the robot's centre of
    mass at t = 0 of every body but the rotor's spin (summed here body by body: ``Izz + m
    |c_i - c|^2``); ``P(e) = K_p e``, or on the braking curve ``+-(2 sqrt(K_p tau_max |e|)
    - tau_max)`` in mode braking_above (+) or braking_below (-). The torque: 0 in mode
    momentum_limited, ``+tau_max`` in torque_above, ``-tau_max`` in torque_below, ``tau_c``
    otherwise (the modes as given: a random case may hold two at once)."""
    robot, nv = system.robot, system.robot.nv
    out = np.zeros(nv)
    att = system.scenario.attitude
    if att.law != "reaction_wheel":
        return out
    model = robot.model
    jid = model.getJointId(att.joint)
    w = model.idx_vs[jid]
    data = model.createData()
    pin.forwardKinematics(model, data, system.q0)
    bodies = [
        (model.inertias[i].mass, data.oMi[i].act(model.inertias[i].lever),
         data.oMi[i].rotation @ model.inertias[i].inertia @ data.oMi[i].rotation.T)
        for i in range(1, model.njoints)
    ]  # fmt: skip
    total = sum(m for m, _, _ in bodies)
    c = sum(m * p for m, p, _ in bodies) / total
    J_r = float(model.inertias[jid].inertia[2, 2])
    I_0 = sum(inertia[2, 2] + m * float(np.sum((p - c)[:2] ** 2)) for m, p, inertia in bodies)
    I_0 -= J_r
    wn, zeta = att.bandwidth, att.damping
    phi0 = math.radians(system.scenario.initial.base_phi_deg)
    K_p, K_d, tau_max, e = I_0 * wn**2, 2 * zeta * wn * I_0, att.torque_max, x[2] - phi0
    part = system.part("attitude")
    above, below, held, brake_up, brake_down = mode[part.modes.start : part.modes.start + 5]
    side = int(brake_up) - int(brake_down)
    p = side * (2 * math.sqrt(K_p * tau_max * abs(e)) - tau_max) if side else K_p * e
    cmd = p + K_d * x[nv + 2]
    if held:
        tau = 0.0
    elif above or below:
        tau = tau_max * (int(above) - int(below))
    else:
        tau = cmd
    out[w] = tau
    dx[part.states.start] = tau * x[nv + w]  # the motor's power, torque times joint rate
    return out


def waypoint_references(system, t, x):
    """The waypoints path's tip references and grasp normals at ``t`` (the docking phase),
    typed from its definition: the quintic at rest at both ends through the anchor (the
    path's state) and the poses, built here at once with scipy, each tip's grasp-phase
    reference at t0 carried as a point of the object, each normal turned with the pose."""
    sc, n = system.scenario, system.n_arms
    tr, path = sc.trajectory, sc.path
    anchor = x[system.part("path").states]
    poses = np.array(path.poses)
    poses[:, 2] = np.radians(poses[:, 2])
    rest = [(1, np.zeros(3)), (2, np.zeros(3))]
    spline = make_interp_spline(
        [tr.t0, *path.times], np.vstack([anchor, poses]), k=5, bc_type=(rest, rest)
    )
    if t >= path.times[-1]:
        p, p_dot, p_ddot = spline(path.times[-1]), np.zeros(3), np.zeros(3)
    else:
        p, p_dot, p_ddot = spline(t), spline(t, nu=1), spline(t, nu=2)
    turn = rot(p[2] - anchor[2])
    v_ref, a_ref, normals, normal_dots = [], [], [], []
    for k in range(n):
        grip = system.tip0[k] + tr.A * tr.t0 * system.squeeze[k]  # the reference at t0
        r = turn @ (grip - anchor[:2])  # the lever, world
        Jr = np.array([-r[1], r[0]])
        v_ref.append(p_dot[:2] + p_dot[2] * Jr)
        a_ref.append(p_ddot[:2] + p_ddot[2] * Jr - p_dot[2] ** 2 * r)
        n_k = turn @ system.squeeze[k]
        normals.append(n_k)
        normal_dots.append(p_dot[2] * np.array([-n_k[1], n_k[0]]))
    return v_ref, a_ref, normals, normal_dots


def random_cases(system, count, seed):
    """``count`` (t, x, mode): states scattered about the initial one, cycling every mode."""
    rng = np.random.default_rng(seed)
    x0 = system.initial_state()
    switches = [g.mode for g in system.guard_list if g.mode is not None]
    combos = list(itertools.product((0, 1), repeat=1 + len(switches)))
    for i in range(count):
        x = x0 + 0.05 * rng.standard_normal(x0.size)
        mode = np.zeros(system.n_modes, dtype=np.intc)
        bits = combos[i % len(combos)]
        mode[0] = bits[0]
        mode[switches] = bits[1:]
        yield float(rng.uniform(0.0, system.scenario.trajectory.t_end)), x, mode


def n_link_scenario(n_links, directory):
    spec = importlib.util.spec_from_file_location("bench", ROOT / "benchmarks" / "run.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench.arm_scenario(n_links, directory)


#: A turn of 30 degrees and a shift, over 0.6 s of the paper's 0.75 s of docking.
WAYPOINTS = {
    "path.law": "waypoints",
    "path.poses": [[-0.07, 0.406, 15.0], [-0.14, 0.34, 30.0]],
    "path.times": [2.3, 2.6],
}
SCENARIOS = {
    "paper": {},
    # alpha < 1 weighs the base's columns of A_m (Eq 1); M_c != 1 scales the effort rows.
    "alpha_and_M_c": {"controller.alpha": 0.4, "controller.M_c": 2.5, "adaptive.K_ini": 0.3},
    "other_object_and_gripper": {"object.mass": 2.0, "object.inertia": 0.3, "contact.K_g": 1e4},
    "no_foundation_drive": {"controller.beta": 0.0},
    "hunt_crossley": {"contact.law": "hunt_crossley", "contact.K": 900.0, "contact.n": 1.3},
    "lagging_sensor": {"sensor.tau": 0.002},
    # Coulomb's tangential law, sticking and slipping either way (the modes cycle).
    "coulomb": {"contact.tangential": "coulomb", "contact.mu_s": 0.3, "contact.mu_k": 0.2},
    "coulomb_hunt_crossley": {
        "contact.tangential": "coulomb",
        "contact.law": "hunt_crossley",
        "contact.mu_s": 0.2,
        "contact.mu_k": 0.2,
    },
    # The force-tracking law corrects the reference (v_corr, a_corr) and books what the
    # closed loop neglected; with an ideal sensor and with a lagging one, on a stiff gripper.
    "force_tracking": {"force_limit.law": "force_tracking", "contact.K_g": 1e4},
    "force_tracking_lagging_sensor": {
        "force_limit.law": "force_tracking",
        "contact.K_g": 1e4,
        "sensor.tau": 0.002,
    },
    # The transposed-Jacobian controller (no foundation), its reference corrected by the
    # force-tracking law.
    "jacobian_transpose": {
        "controller.law": "jacobian_transpose",
        "force_limit.law": "force_tracking",
    },
    # The waypoints path: the references carried with a turning pose, the normals turning
    # (P_dot in the effort rows, n_dot in the force-tracking law's correction), before the
    # last pose and holding it; with each controller.
    "waypoints": WAYPOINTS,
    "waypoints_force_tracking": {
        **WAYPOINTS,
        "force_limit.law": "force_tracking",
        "contact.K_g": 1e4,
        "sensor.tau": 0.002,
    },
    "waypoints_jacobian_transpose": {
        **WAYPOINTS,
        "controller.law": "jacobian_transpose",
        "force_limit.law": "force_tracking",
    },
    "jacobian_transpose_lagging_sensor": {
        "controller.law": "jacobian_transpose",
        "controller.K_p": 3e3,
        "controller.K_d": 50.0,
        "force_limit.law": "force_tracking",
        "sensor.tau": 0.002,
    },
}


#: The wheeled robot (scenarios/reaction_wheel.toml), its motor in each mode, with each
#: controller; its rotor free (law "none"); the small wheel's rotor inertia in the model.
WHEEL_SCENARIOS = {
    "reaction_wheel": ("reaction_wheel", {}),
    "reaction_wheel_small": ("reaction_wheel_small", {}),
    "reaction_wheel_transpose": (
        "reaction_wheel",
        {"controller.law": "jacobian_transpose", "force_limit.law": "force_tracking"},
    ),
    "free_rotor": ("reaction_wheel", {"attitude.law": "none"}),
}


@pytest.mark.parametrize("name", list(WHEEL_SCENARIOS))
def test_rhs_equals_the_oracle_with_a_momentum_wheel(name):
    base, overrides = WHEEL_SCENARIOS[name]
    system = DockingSystem(load_scenario(base, overrides))
    assert system.rotor == 7  # the wheel's joint, after the arms' four
    check_against_oracle(system, random_cases(system, 64, seed=11))


def check_against_oracle(system, cases):
    for t, x, mode in cases:
        fast = system.rhs(t, x, mode)
        ref, A = oracle_rhs(system, t, x, mode)
        tol = ROUNDING * EPS * np.linalg.cond(A, np.inf) * np.abs(ref).max()
        err = float(np.abs(fast - ref).max())
        assert err <= tol, f"t = {t:.3f}, mode {mode}: |system - oracle| = {err:.3g} > {tol:.3g}"


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_rhs_equals_the_oracle_in_every_mode_and_phase(name):
    system = DockingSystem(load_scenario("paper", SCENARIOS[name]))
    check_against_oracle(system, random_cases(system, 64, seed=7))


def test_rhs_equals_the_oracle_for_longer_arms(tmp_path):
    system = DockingSystem(n_link_scenario(5, tmp_path))
    assert system.robot.nv == 13
    check_against_oracle(system, random_cases(system, 32, seed=8))


def test_guard_values_from_the_rhs_equal_those_of_the_kinematics_only_path():
    """The solver's events read the ring the rhs filled, or observe(): the same laws, two passes."""
    system = DockingSystem(load_scenario("paper"))
    for t, x, mode in random_cases(system, 16, seed=9):
        system.rhs(t, x, mode)
        cached = system.guard_values(t, x, mode)
        fresh = system.observe(t, x, mode)["guards"]
        # Tip velocities J v (the rhs) and Pinocchio's frame velocity (observe) differ by the
        # summation order, ~1e-16 m/s, times K_g, R_g, K_p, R_p <= 1e3: 1e-12 N with margin.
        np.testing.assert_allclose(cached, fresh, rtol=0, atol=1e-11)


def test_the_solvers_compiled_rhs_runs_the_pass_at_the_state_it_is_given():
    """The kernel writes Pinocchio's q and v from x and runs the pass it was bound to: the same
    numbers as the pass run here on q, v taken from x by hand (dynamics.configuration), then
    the kernel's rhs on its Jacobians; each call counted once in nfev."""
    system = DockingSystem(load_scenario("paper"))
    model, data, nv = system.robot.model, system.robot.model.createData(), system.robot.nv
    for t, x, mode in random_cases(system, 8, seed=13):
        q, v = dy.configuration(system.robot, x[:nv]), x[nv : 2 * nv]
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        jacobians = tuple(
            get(model, data, f, pin.LOCAL_WORLD_ALIGNED)
            for get in (pin.getFrameJacobian, pin.getFrameJacobianTimeVariation)
            for f in system.robot.tip_frames
        )
        p = system._pass  # the views of Pinocchio's data that the kernel reads
        p.M[:], p.nle[:], p.base[:] = data.M, data.nle, data.oMi[1].translation
        for f, tip in zip(system.robot.tip_frames, p.tips, strict=True):
            tip[:] = data.oMf[f].translation
        by_hand = system.kernel.rhs(t, x, mode, jacobians)
        before = system.nfev
        fun = system.rhs_in(mode)
        np.testing.assert_array_equal(fun(t, x), by_hand)
        np.testing.assert_array_equal(system.rhs(t, x, mode), by_hand)
        assert system.nfev == before + 2


def test_the_step_ends_events_are_the_sign_changes_of_the_guards_the_rhs_left():
    """DockingKernel.crossings against the rule typed here: event i fires between two step
    ends where its signed value sign_i (guard_i - shift_i) goes from <= 0 to >= 0."""
    system = DockingSystem(load_scenario("paper"))
    rng = np.random.default_rng(14)
    index = np.arange(system.n_guards, dtype=np.intp)[::-1].copy()
    for t, x, mode in random_cases(system, 8, seed=15):
        sign = rng.choice([-1.0, 1.0], index.size)
        shift = sign * SWITCH_HYSTERESIS
        system.rhs(t, x, mode)
        values = sign * (system.observe(t, x, mode)["guards"][index] - shift)
        g = np.where(rng.random(index.size) < 0.5, -1.0, 1.0) * (np.abs(values) + 1.0)
        g[0] = 0.0  # a value at zero where the last step ended counts as not yet crossed
        expected = [i for i in range(index.size) if g[i] <= 0.0 and values[i] >= 0.0]
        before = g.copy()
        assert system.kernel.crossings(t, x, mode, index, sign, shift, g) == expected
        # The new values are the rhs's guards (the kinematics-only pass differs by round-off).
        np.testing.assert_allclose(g, values, rtol=0, atol=1e-11)
        # Another array with the same numbers is not the state the rhs saw: no answer, g kept.
        kept = before.copy()
        assert system.kernel.crossings(t, x.copy(), mode, index, sign, shift, before) is None
        np.testing.assert_array_equal(before, kept)


def test_the_runaway_check_reads_the_robots_velocities():
    system = DockingSystem(load_scenario("paper"))
    nv = system.robot.nv
    x = np.zeros(system.size)
    x[nv + 4] = -3.0  # a joint's rate
    x[2 * nv] = 50.0  # not the robot's: the first controller state
    assert system.kernel.speed(x) == 3.0


def test_a_piece_integrated_with_either_rhs_agrees_in_units_of_the_solver_tolerance():
    """The first 0.5 s of the paper run (contact held, force control off) with both."""
    system = DockingSystem(load_scenario("paper"))
    x0 = system.initial_state()
    mode = system.initial_mode(x0)
    rtol, atol = 1e-10, 1e-12
    runs = [
        solve_ivp(f, (0.0, 0.5), x0, method="DOP853", rtol=rtol, atol=atol)
        for f in (
            lambda t, x: system.rhs(t, x, mode),
            lambda t, x: oracle_rhs(system, t, x, mode)[0],
        )
    ]
    a, b = runs[0].y[:, -1], runs[1].y[:, -1]
    # Each run is within a few tolerances of the true solution; the two differ by far less,
    # since their right-hand sides differ by round-off only.
    assert np.max(np.abs(a - b) / (atol + rtol * np.abs(a))) < 1.0


# --------------------------------------------------------------------------- the parts


def test_the_paper_system_has_the_layout_its_parts_imply():
    system = DockingSystem(load_scenario("paper"))
    kinds = [(p.kind, p.arm) for p in system.parts]
    assert kinds == [
        ("robot", None),
        ("contact", 0), ("sensor", 0), ("force_limit", 0), ("controller", 0),
        ("contact", 1), ("sensor", 1), ("force_limit", 1), ("controller", 1),
        ("object", None), ("path", None),
    ]  # fmt: skip
    sizes = {(p.kind, p.arm): p.states.stop - p.states.start for p in system.parts}
    # Robot: qm and v (nv = 7); controller: q_f, q_f_dot (3 each), z (2) and its 8 energy
    # books; Eq 15's Y; the contact its dissipated energy, its pad's anchor and its gripper's
    # free compression; the ideal sensor has no state; the object: pose and rate.
    assert sizes[("robot", None)] == 14 and sizes[("object", None)] == 6
    assert sizes[("path", None)] == 0  # the paper's path is a function of time
    assert [sizes[("controller", k)] for k in (0, 1)] == [16, 16]
    assert [sizes[("force_limit", k)] for k in (0, 1)] == [1, 1]
    assert [sizes[("contact", k)] for k in (0, 1)] == [3, 3]
    assert [sizes[("sensor", k)] for k in (0, 1)] == [0, 0]
    assert system.size == 60
    # The blocks tile the state, in order, with no gap.
    stops = [p.states.start for p in system.parts[1:]] + [system.size]
    assert [p.states.stop for p in system.parts] == stops
    # Modes: the phase, then per arm in contact and swi (Eq 14).
    assert system.n_modes == 5
    names = [(p.kind, p.arm, m) for p in system.parts for m in p.mode_names]
    assert names == [
        ("contact", 0, "in_contact"), ("force_limit", 0, "swi"),
        ("contact", 1, "in_contact"), ("force_limit", 1, "swi"),
    ]  # fmt: skip
    # A lagging sensor adds its sensed force to each arm's state.
    lagging = DockingSystem(load_scenario("paper", {"sensor.tau": 0.002}))
    assert lagging.size == 62
    assert [p.state_names for p in lagging.parts_of("sensor")] == [("F_s",), ("F_s",)]
    events = {(g.on, g.off) for g in system.guard_list}
    assert events == {("force_control_on", "force_control_off"), ("contact_on", "contact_lost"),
                      ("crush", "")}  # fmt: skip


def test_the_grasp_geometry_is_the_papers_object_for_two_arms():
    """readings, section 2: midway between the tips, x-axis along their line, width their distance."""
    system = DockingSystem(load_scenario("paper"))
    tips = system.tip0
    axis = tips[0] - tips[1]
    np.testing.assert_allclose(system.obj0[:2], tips.mean(axis=0), rtol=0, atol=1e-15)
    assert system.obj0[2] == pytest.approx(math.atan2(axis[1], axis[0]), abs=1e-15)
    width = float(np.linalg.norm(axis))
    # The faces: +x and -x of the object, each at half the width (round-off of O(1) m).
    for face, side in zip(system.faces, (1.0, -1.0), strict=True):
        np.testing.assert_allclose(face.normal, (side, 0.0), rtol=0, atol=1e-15)
        assert face.offset == pytest.approx(width / 2, abs=1e-15)
    # Every tip touches its face with zero force at t = 0 (compression 0 to round-off).
    x = system.initial_state()
    out = system.observe(0.0, x, system.initial_mode(x))["outputs"]
    for part in system.parts_of("contact"):
        c = out[part.outputs]
        assert abs(c[part.output_names.index("compression")]) < 1e-15
        assert c[part.output_names.index("normal")] == 0.0


def test_an_unknown_law_names_the_laws_that_exist():
    for key in ("contact.law", "force_limit.law"):
        where = re.escape(f'overrides["{key}"]')
        with pytest.raises(ffdock.ScenarioError, match=rf"^{where}: got 'nope'; expected one of"):
            load_scenario("paper", {key: "nope"})


def test_a_missing_extension_is_an_install_error_that_says_how_to_build_it():
    code = (
        "import sys; sys.modules['ffdock._grasp'] = None\n"
        "from ffdock import cli\n"
        "raise SystemExit(cli.main(['dock', '--no-plots', '--no-html', '--quiet']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.startswith("ffdock: error: ffdock's compiled _grasp is not built")
    assert "hatch_build.py" in proc.stderr and proc.stderr.count("\n") == 1


def test_the_kernel_checks_sizes_before_its_unchecked_loops():
    """Its loops run without bounds checks, so a wrong size must stop at the door."""
    system = DockingSystem(load_scenario("paper"))
    x, nv = system.initial_state(), system.robot.nv
    mode = system.initial_mode(x)
    jac = tuple(np.zeros((6, nv)) for _ in range(4))
    with pytest.raises(ValueError, match=f"x has {x.size - 1} entries and mode"):
        system.kernel.rhs(0.0, x[:-1], mode, jac)
    with pytest.raises(ValueError, match=rf"a Jacobian is 6 x {nv - 1}, expected \(>= 2\) x {nv}"):
        system.kernel.rhs(0.0, x, mode, (*jac[:3], np.zeros((6, nv - 1))))
    with pytest.raises(ValueError, match="mode 4, expected 60 and 5"):
        system.kernel.rhs(0.0, x, mode[:-1], jac)


def test_a_mass_matrix_that_is_not_positive_definite_is_reported():
    system = DockingSystem(load_scenario("paper"))
    x = system.initial_state()
    system._pass.M[:] = 0.0  # the kernel reads Pinocchio's M through this view
    jac = tuple(np.zeros((6, system.robot.nv)) for _ in range(4))
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        system.kernel.rhs(0.0, x, system.initial_mode(x), jac)


def test_a_non_finite_derivative_is_reported_by_entry():
    system = DockingSystem(load_scenario("paper"))
    x = system.initial_state()
    obj = system.part("object").states.start
    x[obj + 3] = np.inf  # the object's x velocity is also its pose rate
    no_contact = np.zeros(system.n_modes, dtype=np.intc)  # so that nothing else sees it
    with pytest.raises(FloatingPointError, match=rf"entry {obj}\)"):
        system.rhs(0.0, x, no_contact)


# --------------------------------------------------------------------------- three arms


THIRD_ARM = """
  <link name="bottom_upper_arm">
    <inertial><origin xyz="0.075 0 0" rpy="0 0 0"/><mass value="5.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="bottom_shoulder" type="revolute">
    <parent link="base"/><child link="bottom_upper_arm"/>
    <origin xyz="0 0.12 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1000" velocity="10"/>
  </joint>
  <link name="bottom_forearm">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="bottom_elbow" type="revolute">
    <parent link="bottom_upper_arm"/><child link="bottom_forearm"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1000" velocity="10"/>
  </joint>
  <link name="bottom_tip"/>
  <joint name="bottom_tip_joint" type="fixed">
    <parent link="bottom_forearm"/><child link="bottom_tip"/><origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def three_arm_scenario(tmp_path_factory):
    """The stiff-gripper scenario on the paper's robot with a third 2-DOF arm from the base's
    top edge, its tip below the object: it presses the object's bottom face."""
    urdf = tmp_path_factory.mktemp("three_arm") / "three_arm.urdf"
    text = dy.data_path("urdf", "dual_arm_free_flyer.urdf").read_text()
    urdf.write_text(text.replace("</robot>", THIRD_ARM))
    base = load_scenario("stiff_gripper", {"trajectory.t0": 1.5, "trajectory.t_end": 1.8})
    return dataclasses.replace(
        base,
        name="three_arm",
        robot=RobotSpec(
            urdf=str(urdf),
            tips=("right_tip", "left_tip", "bottom_tip"),
            labels=("R", "L", "B"),
        ),
        initial=dataclasses.replace(
            base.initial,
            joints_deg={**base.initial.joints_deg, "bottom_shoulder": 30.0, "bottom_elbow": -60.0},
        ),
    )


@pytest.fixture(scope="module")
def three_arm_run(three_arm_scenario):
    return simulate(three_arm_scenario)


def test_three_arm_layout_has_the_sizes_its_parts_imply(three_arm_scenario):
    system = DockingSystem(three_arm_scenario)
    nv = 3 + 6  # planar root and three 2-DOF arms
    assert system.robot.nv == nv and system.n_arms == 3
    # Robot 2 nv; per arm a controller (2 x 3 + 2 and 8 books), Eq 15's Y and its contact's
    # book, pad anchor and free compression (the ideal sensor has no state); the object 6.
    assert system.size == 2 * nv + 3 * (16 + 1 + 3) + 6
    assert system.n_modes == 1 + 3 * 2  # the phase; per arm swi and in contact
    assert len(system.guard_list) == 3 * 3  # per arm: F_lim, contact, crush
    assert len(system.faces) == 3
    # The third face is the object's bottom: its outward normal points down (world -y).
    normal = rot(system.obj0[2]) @ np.array(system.faces[2].normal)
    assert normal[1] < -0.9
    names = [name for name, _ in csv_columns(("R", "L", "B"))]
    assert len(names) == 2 + 3 * 4 + 3 + 3 + 9 and "F_B" in names and "gamma_B" in names


def test_three_arm_rhs_equals_the_oracle(three_arm_scenario):
    system = DockingSystem(three_arm_scenario)
    check_against_oracle(system, random_cases(system, 32, seed=11))


def test_three_arm_grasp_pushes_never_pulls_and_conserves_momentum(
    three_arm_scenario, three_arm_run
):
    r = three_arm_run
    assert r.status == "ok"
    assert r.force.shape == (r.t.size, 3)
    assert np.all(r.force >= 0.0)
    # Every arm made contact and pressed (the grasp is real, not a run of zeros).
    assert np.all(r.force.max(axis=0) > 10.0), r.force.max(axis=0)
    np.testing.assert_array_equal(r.momentum[0], 0.0)
    # Momentum: as in the two-arm run (tests/test_simulate.py), the drift is integration error
    # only: 100 x tighter tolerances cut it at least tenfold, and there it is below 1e-8 of
    # what the object carries (here little: three arms squeeze it from three sides, so the
    # default tolerances leave 1.5e-8 of it).
    tight = dataclasses.replace(
        three_arm_scenario,
        solver=dataclasses.replace(three_arm_scenario.solver, rtol=1e-10, atol=1e-12),
    )
    loose_d, tight_d = r.momentum_drift(), simulate(tight).momentum_drift()
    for key in ("linear_rel", "angular_rel"):
        assert tight_d[key] * 10 <= loose_d[key], (key, loose_d[key], tight_d[key])
        assert tight_d[key] < 1e-8, (key, tight_d[key])


def test_three_arm_modes_start_in_contact_with_force_control_off(three_arm_scenario):
    system = DockingSystem(three_arm_scenario)
    x = system.initial_state()
    mode = system.initial_mode(x)
    for k in range(3):
        assert mode[system.mode_index("contact", k, "in_contact")] == 1
        assert mode[system.mode_index("force_limit", k, "swi")] == 0
    guards = system.observe(0.0, x, mode)["guards"]
    contact = [g for g in system.guard_list if g.on == "contact_on"]
    assert all(guards[g.index] >= -SWITCH_HYSTERESIS for g in contact)


# --------------------------------------------------------------------------- the series


def rhs_samples(system, cases):
    """What the right-hand side shows at each case: its outputs and guards (the closed loop
    solved, the controllers' stored energies from its books), the tips, and Pinocchio's
    momentum and kinetic energy of the robot from computeAllTerms."""
    out = {"outputs": [], "guards": [], "tip": [], "tip_vel": [], "momentum": [], "kinetic": []}
    robot = system.robot
    model, data, nv = robot.model, robot.model.createData(), robot.nv
    for t, x, mode in cases:
        system.rhs(t, x, mode)
        out["outputs"].append(system.kernel.outputs.copy())
        out["guards"].append(system.kernel.guards.copy())
        q, v = dy.configuration(robot, x[:nv]), x[nv : 2 * nv]
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        out["tip"].append([data.oMf[f].translation[:2].copy() for f in robot.tip_frames])
        out["tip_vel"].append(
            [(pin.getFrameJacobian(model, data, f, LWA) @ v)[:2] for f in robot.tip_frames]
        )
        # About the world origin: L = L_G + c x p, with hg at the centre of mass c.
        p, L_G, c = data.hg.linear, data.hg.angular, data.com[0]
        out["momentum"].append([p[0], p[1], L_G[2] + c[0] * p[1] - c[1] * p[0]])
        M = np.triu(data.M) + np.triu(data.M, 1).T
        out["kinetic"].append(0.5 * v @ M @ v)  # v^T M v / 2
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("name", ["paper", "lagging_sensor", "hunt_crossley", "force_tracking"])
def test_the_compiled_pass_over_the_samples_shows_what_the_rhs_shows(name):
    """samples() (observation pass, no solve) against the rhs (full pass and solve) at the same
    states: the same laws on the same numbers, so equal to the round-off of the tip velocity
    (J v summed by Pinocchio in the reference, by the kernel in samples())."""
    overrides = {"force_limit.law": "force_tracking"} if name == "force_tracking" else {}
    system = DockingSystem(load_scenario("paper", {**SCENARIOS.get(name, {}), **overrides}))
    cases = list(random_cases(system, 48, seed=21))
    ref = rhs_samples(system, cases)
    got = system.samples(
        np.array([c[0] for c in cases]), np.array([c[1] for c in cases]), [c[2] for c in cases]
    )
    for key, value in ref.items():
        # 1e3 (the largest gain acting on a velocity, N s/m or N/m) x 100 eps of each value's
        # scale: the summation order of J v and of the momentum's cross product.
        scale = max(float(np.abs(value).max()), 1.0)
        np.testing.assert_allclose(
            got[key], value, rtol=0, atol=1e3 * ROUNDING * EPS * scale, err_msg=key
        )


def run_with_samples(scenario, monkeypatch):
    """A run and what its series were made from: the samples' times, states, rates, modes."""
    simulate_module = importlib.import_module("ffdock.simulate")

    captured, collect = {}, simulate_module.collect

    def capture(system, t, X, dX, modes, **kwargs):
        captured.update(t=t, X=X, dX=dX, modes=modes)
        return collect(system, t, X, dX, modes, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(simulate_module, "collect", capture)
        result = simulate_module.simulate(scenario)
    return result, captured


def worst_power_error(scenario, monkeypatch):
    """The largest difference, over the controllers' books, between the run's power series
    (the dense output's rate) and the right-hand side's rate at the same samples, relative to
    that book's peak power."""
    result, cap = run_with_samples(scenario, monkeypatch)
    system = DockingSystem(scenario)
    samples = zip(cap["t"], cap["X"], cap["modes"], strict=True)
    exact = np.array([system.rhs(t, x, m) for t, x, m in samples])
    worst = 0.0
    for part in system.parts_of("controller"):
        tip = system.robot.tips[part.arm]
        for name in part.state_names:
            if not name.startswith(("W_", "D_")):
                continue
            rate = name.replace("W_", "P_", 1).replace("D_", "P_dissipated_", 1)
            i = part.states.start + part.state_names.index(name)
            peak = float(np.abs(exact[:, i]).max())
            if peak > 0.0:
                err = float(np.abs(result.power[f"{rate}_{tip}"] - exact[:, i]).max())
                worst = max(worst, err / peak)
    return worst


def test_the_books_powers_are_the_rhs_rates_to_the_dense_outputs_accuracy(monkeypatch):
    """The controllers' powers come from the solver's dense output, not from a second solve:
    at the paper's tolerances within 1e-5 of each power's peak (measured 1.9e-6: the
    interpolant's derivative error, in the docking phase's long steps), and 100 times tighter
    tolerances shrink that error at least 10 times (an interpolant's error, not a bias)."""
    scenario = load_scenario("paper")
    loose = worst_power_error(scenario, monkeypatch)
    tight = worst_power_error(
        dataclasses.replace(
            scenario,
            solver=dataclasses.replace(
                scenario.solver, rtol=scenario.solver.rtol / 100, atol=scenario.solver.atol / 100
            ),
        ),
        monkeypatch,
    )
    assert loose <= 1e-5, loose
    assert tight <= loose / 10, (loose, tight)
    print(f"power error: {loose:.2e} of the peak at the paper's tolerances, {tight:.2e} tighter")


# --------------------------------------------------------------------------- a moving object

TWIST0 = [0.02, -0.01, 0.05]  # m/s, m/s, rad/s: drifting and spinning as the grasp begins


def test_an_object_drifting_and_spinning_at_t0_carries_its_momentum_into_the_run():
    """At t = 0 the robot is at rest and the object moves with twist0, so the total momentum
    is the object's: p = M_b v, L_z = I_b omega + M_b (c x v)_z about the world origin."""
    scenario = load_scenario("paper", {"object.twist0": TWIST0})
    result = simulate(scenario)
    assert result.status == "ok" and result.t[-1] == scenario.trajectory.t_end
    m, inertia = scenario.object.mass, scenario.object.inertia
    c, (vx, vy, w) = result.obj[0, :2], TWIST0
    expected = [m * vx, m * vy, inertia * w + m * (c[0] * vy - c[1] * vx)]
    # the sampled momentum is Pinocchio's and the object's at t = 0: round-off of ~1 kg m/s
    np.testing.assert_allclose(result.momentum[0], expected, rtol=0, atol=100 * EPS)


def test_total_momentum_is_conserved_with_a_moving_object_in_units_of_the_tolerance():
    """Robot plus object, no longer zero: its drift below 1e-8 of the larger of the initial
    momentum and the largest the object carries at the default tolerances (measured 1.8e-9),
    and 100 times tighter tolerances shrink it at least 10 times (measured 55 times)."""
    scenario = load_scenario("paper", {"object.twist0": TWIST0})
    loose = simulate(scenario).momentum_drift()
    sv = scenario.solver
    tight = simulate(
        dataclasses.replace(
            scenario, solver=dataclasses.replace(sv, rtol=sv.rtol / 100, atol=sv.atol / 100)
        )
    ).momentum_drift()
    for key in ("linear_rel", "angular_rel"):
        assert loose[key] <= 1e-8, (key, loose[key])
        assert tight[key] <= loose[key] / 10, (key, loose[key], tight[key])


@pytest.mark.parametrize(
    "value, expected",
    [
        ([0.1, 0.2], "got 2 entries; expected [vx, vy, omega]"),
        ([0.1, "x", 0.0], 'overrides["object.twist0"][1]'),
    ],
)
def test_a_twist0_that_is_not_three_or_six_numbers_is_a_one_line_error(value, expected):
    with pytest.raises(ffdock.FfdockError, match=re.escape(expected)) as info:
        load_scenario("paper", {"object.twist0": value})
    assert "\n" not in str(info.value)
