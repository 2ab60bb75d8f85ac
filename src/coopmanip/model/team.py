"""The team model: n arms (one Pinocchio model) rigidly holding one load (theory §1-§2).

One :class:`TeamModel` wraps a single Pinocchio model in which each arm is a subtree of the
universe placed at its base pose, so that every rigid-body algorithm runs once per control step
for the whole team, and the joint-space inertia B and the stacked Jacobian J come out
block-diagonal by construction. :meth:`TeamModel.update` computes, from one measured
:class:`TeamState`, every model quantity of theory §1-§2 (:class:`TeamQuantities`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError
from ..geometry import Array, rpy_to_matrix
from ..linalg import symmetrize_upper
from .arms import ArmDescription, prepared_urdf
from .kinematics import grasp_kinematics, grasp_rotations, load_inertia, load_terms
from .load import Grasp, LoadSpec

GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class ArmMount:
    """An arm and where its base stands in the world.

    Attributes:
        description: the arm (URDF, grasp frame...).
        base_position_m: base origin in the world [m], (3,).
        base_rpy_rad: base orientation, roll-pitch-yaw [rad], (3,).
    """

    description: ArmDescription
    base_position_m: Array
    base_rpy_rad: Array

    @property
    def T_world_base(self) -> pin.SE3:
        return pin.SE3(rpy_to_matrix(self.base_rpy_rad), np.asarray(self.base_position_m, float))


@dataclass(frozen=True)
class TeamSpec:
    """n >= 2 arms, one load, one grasp per arm, and the load's initial pose.

    Attributes:
        arms: the mounted arms, arm 1 first, (n,).
        grasps: grasp i belongs to arm i, (n,).
        load: the load.
        load_position0_m: initial position of the load CoM in the world [m], (3,).
        load_rpy0_rad: initial load attitude [rad], (3,).
    """

    arms: tuple[ArmMount, ...]
    grasps: tuple[Grasp, ...]
    load: LoadSpec
    load_position0_m: Array
    load_rpy0_rad: Array

    def __post_init__(self) -> None:
        if len(self.arms) < 2:
            raise ConfigError("arms", len(self.arms), "a team needs at least 2 arms")
        if len(self.grasps) != len(self.arms):
            raise ConfigError(
                "grasps", len(self.grasps), f"one grasp per arm ({len(self.arms)} arms)"
            )

    @property
    def n_arms(self) -> int:
        return len(self.arms)

    @property
    def T_world_load0(self) -> pin.SE3:
        return pin.SE3(rpy_to_matrix(self.load_rpy0_rad), np.asarray(self.load_position0_m, float))

    def T_world_grasp0(self, i: int) -> pin.SE3:
        """Where arm i's grasp frame must be at the initial load pose."""
        g = self.grasps[i]
        return self.T_world_load0 * pin.SE3(np.asarray(g.R_load_grasp), np.asarray(g.r_b_m))


@dataclass
class TeamState:
    """What a controller may measure.

    Attributes:
        q: stacked joint angles gamma [rad], (N,).
        dq: stacked joint rates dgamma [rad/s], (N,).
        p_L: load CoM position, world [m], (3,).
        eta_L: load roll-pitch-yaw [rad], (3,).
        v_L: load twist [dp_L/dt; omega_L], world [m/s, rad/s], (6,).
        tau_sensed: the joint torques the joint torque sensors measured over the last control
            period [N m], (N,), or None for a plant without them.
        h_sensed: the wrenches the wrist force/torque sensors measured over the last control
            period, [f_i; m_i about grasp point i] applied by arm i to the load, world,
            stacked (6n,), or None for a plant without them.
    """

    q: Array
    dq: Array
    p_L: Array
    eta_L: Array
    v_L: Array
    tau_sensed: Array | None = None
    h_sensed: Array | None = None

    def copy(self) -> TeamState:
        return TeamState(
            self.q.copy(),
            self.dq.copy(),
            self.p_L.copy(),
            self.eta_L.copy(),
            self.v_L.copy(),
            None if self.tau_sensed is None else self.tau_sensed.copy(),
            None if self.h_sensed is None else self.h_sensed.copy(),
        )

    @property
    def x_L(self) -> Array:
        """Load pose [p_L; eta], (6,)."""
        return np.concatenate([self.p_L, self.eta_L])


@dataclass
class TeamQuantities:
    """Every model quantity of theory §1-§2 at one state (n arms, N joints).

    Attributes (shapes):
        R_L (3,3): load attitude. r (n,3): world vectors CoM -> grasp point i.
        T (3,3), dT (3,3): Euler-rate map and its time derivative; TT, dTT, TT_inv (6,6).
        deta (3,): Euler rates of the load. dx_L (6,): [dp_L; deta].
        G (6,6n), G_pinv (6n,6), P_G (6n,6n): grasp matrix, right pseudo-inverse, ker-G projector.
        M (6,6), b_L (6,): load inertia [m I3, I_w] and bias [m g0 e_z; omega x (I_w omega)].
        J (6n,N), dJ (6n,N): stacked grasp-frame Jacobians (LOCAL_WORLD_ALIGNED) and rates.
        J_p (3n,N), dJ_p (3n,N): their linear rows.
        B (N,N), b_R (N,): joint-space inertia and nonlinear effects C dgamma + g_R.
        p (3n,): stacked grasp-point positions from forward kinematics. R_grasp (n,3,3).
    Dense compound matrices (P_c, P_c^+, P_d, BB) are computed on first access.
    """

    n: int
    N: int
    R_L: Array
    r: Array
    T: Array
    dT: Array
    deta: Array
    G: Array
    G_pinv: Array
    M: Array
    b_L: Array
    J: Array
    dJ: Array
    B: Array
    b_R: Array
    p: Array
    R_grasp: Array
    T_inv: Array | None = None
    I_w: Array | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def P_G(self) -> Array:
        """P_G = I_6n - G^+ G, (6n, 6n), the projector onto ker G (computed on first use)."""
        if "P_G" not in self._cache:
            self._cache["P_G"] = np.eye(6 * self.n) - self.G_pinv @ self.G
        return self._cache["P_G"]

    @property
    def TT(self) -> Array:
        out = np.eye(6)
        out[3:, 3:] = self.T
        return out

    @property
    def TT_inv(self) -> Array:
        out = np.eye(6)
        out[3:, 3:] = self.T_inv if self.T_inv is not None else np.linalg.inv(self.T)
        return out

    @property
    def dTT(self) -> Array:
        out = np.zeros((6, 6))
        out[3:, 3:] = self.dT
        return out

    @property
    def J_p(self) -> Array:
        return self.J.reshape(self.n, 6, self.N)[:, :3, :].reshape(3 * self.n, self.N)

    @property
    def dJ_p(self) -> Array:
        return self.dJ.reshape(self.n, 6, self.N)[:, :3, :].reshape(3 * self.n, self.N)

    @property
    def b(self) -> Array:
        """b = [b_L; b_R], (6+N,)."""
        return np.concatenate([self.b_L, self.b_R])

    @property
    def BB(self) -> Array:
        """blkdiag(M, B), (6+N, 6+N)."""
        out = np.zeros((6 + self.N, 6 + self.N))
        out[:6, :6] = self.M
        out[6:, 6:] = self.B
        return out

    @property
    def P_c(self) -> Array:
        """P_c = [[G, 0], [-J^T, I_N]], (6+N, 6n+N) (theory (3))."""
        n6, N = 6 * self.n, self.N
        out = np.zeros((6 + N, n6 + N))
        out[:6, :n6] = self.G
        out[6:, :n6] = -self.J.T
        out[6:, n6:] = np.eye(N)
        return out

    @property
    def P_c_pinv(self) -> Array:
        """P_c^+ = [[G^+, 0], [J^T G^+, I_N]], (6n+N, 6+N) (theory §3)."""
        n6, N = 6 * self.n, self.N
        out = np.zeros((n6 + N, 6 + N))
        out[:n6, :6] = self.G_pinv
        out[n6:, :6] = self.J.T @ self.G_pinv
        out[n6:, 6:] = np.eye(N)
        return out

    @property
    def P_d(self) -> Array:
        """P_d = [[G^+ G, 0], [-J^T P_G, I_N]], (6n+N, 6n+N) (theory §3)."""
        n6, N = 6 * self.n, self.N
        out = np.zeros((n6 + N, n6 + N))
        out[:n6, :n6] = self.G_pinv @ self.G
        out[n6:, :n6] = -self.J.T @ self.P_G
        out[n6:, n6:] = np.eye(N)
        return out


class TeamModel:
    """The controller's model of the team (Pinocchio) plus the load and grasps.

    Attributes:
        spec: the team it models. n: number of arms. N: total joints.
        model, data: the single Pinocchio model of all arms and its data.
        arm_slices: columns of arm i in gamma, (n,) slices.
        grasp_frame_ids: Pinocchio frame index of each arm's grasp frame, (n,).
        effort_limit (N,), q_lower (N,), q_upper (N,): from the URDFs.
        torque_limits (N,): effort_limit with 0 (none given) as +inf, read-only.
        q_nominal (N,): the posture a redundant arm's null-space task holds
            (coopmanip.control.rigid_grasp): each arm's nominal configuration (or the middle of
            its joint range) until the team is placed; the builder then sets the initial
            configuration the inverse kinematics found (coopmanip.sim.build.build_team).
    """

    def __init__(self, spec: TeamSpec) -> None:
        self.spec = spec
        self.n = spec.n_arms
        model = pin.Model()
        self.arm_slices: list[slice] = []
        self.grasp_frame_names: list[str] = []
        for i, mount in enumerate(spec.arms):
            prefix = f"arm{i}/"
            arm_model = _build_arm_model(mount.description, prefix)
            nv0 = model.nv
            model = pin.appendModel(model, arm_model, 0, mount.T_world_base)
            self.arm_slices.append(slice(nv0, model.nv))
            self.grasp_frame_names.append(prefix + mount.description.grasp_frame)
        if model.nq != model.nv:
            raise ModelError("only one-angle joints are supported (nq != nv after loading)")
        self.model = model
        self.data = model.createData()
        self.N = model.nv
        self.grasp_frame_ids = [model.getFrameId(name) for name in self.grasp_frame_names]
        self.effort_limit = np.array(model.effortLimit, dtype=float)
        # the motors' torque bounds: a URDF effort limit of 0 means none
        self.torque_limits = np.where(self.effort_limit > 0, self.effort_limit, np.inf)
        self.torque_limits.setflags(write=False)
        self.q_lower = np.array(model.lowerPositionLimit, dtype=float)
        self.q_upper = np.array(model.upperPositionLimit, dtype=float)
        load = spec.load
        self.mass_kg = load.mass_kg
        self.inertia_b = np.ascontiguousarray(load.inertia_b_kgm2, dtype=float)
        self.r_b = np.ascontiguousarray([g.r_b_m for g in spec.grasps], dtype=float)  # (n, 3)
        self.arm_offsets = np.array([sl.start for sl in self.arm_slices] + [self.N], np.int64)
        self.q_nominal = self.nominal_configuration()

    def nominal_configuration(self) -> Array:
        """Each arm's nominal configuration (its description's nominal_q, else the middle of
        its joint range), stacked (N,)."""
        parts = []
        for i, mount in enumerate(self.spec.arms):
            sl = self.arm_slices[i]
            nq = mount.description.nominal_q
            mid = 0.5 * (self.q_lower[sl] + self.q_upper[sl])
            parts.append(np.asarray(nq, float) if nq is not None else mid)
        return np.concatenate(parts)

    # -- single quantities -------------------------------------------------------------
    def grasp_poses(self, q: Array) -> list[pin.SE3]:
        """World pose of each arm's grasp frame at joint angles q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return [self.data.oMf[f].copy() for f in self.grasp_frame_ids]

    def arm_jacobian(self, q: Array, i: int) -> Array:
        """J_i at q, (6, N_i), grasp frame origin, LOCAL_WORLD_ALIGNED."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        Jf = pin.getFrameJacobian(
            self.model, self.data, self.grasp_frame_ids[i], pin.LOCAL_WORLD_ALIGNED
        )
        return Jf[:, self.arm_slices[i]]

    # -- zero-copy access for the compiled closed loop -------------------------------------
    @functools.cached_property
    def views(self) -> PinocchioViews:
        """:meth:`compiled_views`, made once."""
        return self.compiled_views()

    def compiled_views(self) -> PinocchioViews:
        """Numpy views onto this model's Pinocchio data (no copies: they follow every
        algorithm call), for :mod:`coopmanip.sim.compiled`. Raises ModelError when this
        Pinocchio build does not lay its data out as expected (checked, not assumed)."""
        model, data = self.model, self.data
        views = PinocchioViews(
            J=data.J,
            dJ=data.dJ,
            M=data.M,
            nle=data.nle,
            oMi=_se3_vector_view(data.oMi, model.njoints),
            frame_parent=np.array(
                [model.frames[f].parentJoint for f in self.grasp_frame_ids], np.int64
            ),
            frame_t=np.ascontiguousarray(
                [model.frames[f].placement.translation for f in self.grasp_frame_ids], float
            ),
            frame_R=np.ascontiguousarray(
                [model.frames[f].placement.rotation for f in self.grasp_frame_ids], float
            ),
            support=np.zeros((self.n, self.N), np.bool_),
        )
        for i, f in enumerate(self.grasp_frame_ids):
            for j in model.supports[model.frames[f].parentJoint]:
                if j > 0:
                    views.support[i, model.joints[j].idx_v] = True
        for name in ("J", "dJ", "M", "nle"):
            if not np.shares_memory(getattr(views, name), getattr(data, name)):
                raise ModelError(f"Pinocchio's data.{name} is not exposed as a view")
        return views

    def compute_in_place(self, q: Array, dq: Array) -> None:
        """The three Pinocchio algorithms of :meth:`update` (joint Jacobians and their rates,
        placements, crba, nonLinearEffects), results left in :attr:`data` (read them through
        :meth:`compiled_views`)."""
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, dq)
        pin.crba(self.model, self.data, q)
        pin.nonLinearEffects(self.model, self.data, q, dq)

    # -- the per-step update --------------------------------------------------------------
    def update(self, s: TeamState) -> TeamQuantities:
        """All model quantities at the measured state ``s`` (one call per control step):
        three Pinocchio algorithms (:meth:`compute_in_place`), then the grasp frames' J, dJ,
        positions and orientations from Pinocchio's joint quantities (compiled, held to
        pin.getFrameJacobian / getFrameJacobianTimeVariation by tests/test_compiled.py)."""
        n, N = self.n, self.N
        q = np.ascontiguousarray(s.q, dtype=float)
        dq = np.ascontiguousarray(s.dq, dtype=float)
        self.compute_in_place(q, dq)
        v = self.views
        J, dJ, p = grasp_kinematics(v.J, v.dJ, v.oMi, v.frame_parent, v.frame_t, v.support, dq)
        R_grasp = grasp_rotations(v.oMi, v.frame_parent, v.frame_R)
        B = symmetrize_upper(v.M)
        b_R = v.nle.copy()
        omega = np.ascontiguousarray(s.v_L[3:], dtype=float)
        R_L, T, T_inv, dT, deta, G, G_pinv, I_w, b_L, r = load_terms(
            np.ascontiguousarray(s.eta_L, dtype=float),
            omega,
            self.r_b,
            self.mass_kg,
            self.inertia_b,
            GRAVITY_MPS2,
        )
        M = load_inertia(float(self.mass_kg), I_w)
        return TeamQuantities(
            n=n,
            N=N,
            R_L=R_L,
            r=r,
            T=T,
            dT=dT,
            deta=deta,
            G=G,
            G_pinv=G_pinv,
            M=M,
            b_L=b_L,
            J=J,
            dJ=dJ,
            B=B,
            b_R=b_R,
            p=p,
            R_grasp=R_grasp,
            T_inv=T_inv,
            I_w=I_w,
        )


@dataclass(frozen=True)
class PinocchioViews:
    """Views onto one Pinocchio Data (see :meth:`TeamModel.compiled_views`).

    Attributes:
        J, dJ (6, N): joint Jacobians and their rates, world frame (data.J, data.dJ).
        M (N, N): joint-space inertia, upper triangle (data.M after crba). nle (N,): data.nle.
        oMi (njoints, 12): joint placements, row j = [R_j column-major (9); p_j (3)].
        frame_parent (n,): the joint each grasp frame hangs on. frame_t (n, 3), frame_R
            (n, 3, 3): the frame's placement in that joint's frame. support (n, N): columns of
            J that move frame i.
    """

    J: Array
    dJ: Array
    M: Array
    nle: Array
    oMi: Array
    frame_parent: Array
    frame_t: Array
    frame_R: Array
    support: Array


def _address(a: Array) -> int:
    return int(a.__array_interface__["data"][0])


def _se3_vector_view(vec: object, count: int) -> Array:
    """One (count, 12) float view of a std::vector<SE3> (rotation column-major, then
    translation), after checking element by element that this is how it is stored."""
    import ctypes

    first = vec[0]  # type: ignore[index]
    base = _address(first.rotation)
    for j in range(count):
        X = vec[j]  # type: ignore[index]
        if not (
            X.rotation.flags["F_CONTIGUOUS"]
            and _address(X.rotation) == base + 96 * j
            and _address(X.translation) == base + 96 * j + 72
        ):
            raise ModelError("Pinocchio's SE3 vector is not laid out as 12 doubles per element")
    buf = (ctypes.c_double * (12 * count)).from_address(base)
    return np.frombuffer(buf, dtype=np.float64).reshape(count, 12)  # type: ignore[call-overload]


@functools.cache
def _arm_xml(desc: ArmDescription, prefix: str) -> str:
    return prepared_urdf(desc, prefix)


def _build_arm_model(desc: ArmDescription, prefix: str) -> pin.Model:
    xml = _arm_xml(desc, prefix)  # raises ConfigError for a missing grasp frame
    try:
        return pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"Pinocchio cannot build {desc.urdf_path}: {exc}") from exc
