"""Forward kinematics and the position Jacobian of one arm of a URDF, with Pinocchio.

Every joint that is not an arm joint is locked at its neutral value (a reduced
model), so the solver works on the arm alone, in the order the robot profile names
the joints. Positions are expressed in the profile's base frame (e.g. Pepper's torso),
which must not move with the arm.
"""
from pathlib import Path

import numpy as np
import pinocchio as pin

_REVOLUTE = ('JointModelRX', 'JointModelRY', 'JointModelRZ', 'JointModelRevoluteUnaligned')


def cross_matrix(weight):
    """The (3, 3) matrix C with C @ v = v x weight."""
    wx, wy, wz = np.asarray(weight, dtype=float).tolist()
    return np.array(((0.0, wz, -wy), (-wz, 0.0, wx), (wy, -wx, 0.0)))


#: CROSS_TENSOR @ w == cross_matrix(w), one product for a caller with w in an array.
CROSS_TENSOR = np.stack([cross_matrix(e) for e in np.eye(3)], axis=-1)


class ArmKinematics:
    """The arm chain from `base_frame` to `end_effector_frame` of a URDF."""

    def __init__(self, urdf, joint_names, base_frame, end_effector_frame, locked=None):
        """`locked`: positions of other joints (name -> rad); the rest stay at zero."""
        urdf = Path(urdf)
        if not urdf.is_file():
            raise FileNotFoundError(f'URDF {urdf} does not exist')
        try:
            full = pin.buildModelFromUrdf(str(urdf))
        except (RuntimeError, ValueError) as error:
            raise ValueError(f'URDF {urdf}: Pinocchio cannot read it ({error})') from error
        self.joint_names = tuple(joint_names)
        for name in self.joint_names:
            if not full.existJointName(name):
                revolute = [n for n, j in zip(full.names, full.joints) if j.nq == 1]
                raise ValueError(f'URDF {urdf}: no joint {name!r}; 1-DoF joints are '
                                 f'{", ".join(revolute)}')
            if full.joints[full.getJointId(name)].nq != 1:
                raise ValueError(f'URDF {urdf}: joint {name!r} is not a 1-DoF joint')
        for frame in (base_frame, end_effector_frame):
            if not isinstance(frame, str) or not full.existFrame(frame):
                raise ValueError(f'URDF {urdf}: no link or frame {frame!r}')
        arm_ids = {full.getJointId(n) for n in self.joint_names}
        reference = pin.neutral(full)
        for name, value in (locked or {}).items():
            if not full.existJointName(name) or full.getJointId(name) in arm_ids:
                raise ValueError(f'URDF {urdf}: cannot hold joint {name!r} (unknown or an arm '
                                 f'joint)')
            reference[full.joints[full.getJointId(name)].idx_q] = value
        others = [i for i in range(1, full.njoints) if i not in arm_ids]
        self.model = pin.buildReducedModel(full, others, reference)
        self.data = self.model.createData()
        # Column k of the reduced model's q is joint_names[order[k]]: map both ways.
        model_index = [self.model.joints[self.model.getJointId(n)].idx_q
                       for n in self.joint_names]
        self._to_model = np.array(model_index)
        self._ee = self.model.getFrameId(end_effector_frame)
        base = self.model.getFrameId(base_frame)
        if self.model.frames[base].parentJoint != 0:
            raise ValueError(f'URDF {urdf}: base frame {base_frame!r} moves with the arm')
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        placement = self.data.oMf[base]
        self._base_rotation = placement.rotation.copy()
        self._base_translation = placement.translation.copy()
        self.lower = self.model.lowerPositionLimit[self._to_model].copy()
        self.upper = self.model.upperPositionLimit[self._to_model].copy()
        self._columns = np.array([self.model.joints[self.model.getJointId(n)].idx_v
                                  for n in self.joint_names])
        self.max_velocity = self.model.velocityLimit[self._columns].copy()
        self._q = pin.neutral(self.model)
        # Per-call fast paths (a solver calls these a few times per frame): no index
        # arrays when the reduced model already orders q and v like the profile, no
        # rotation when the base frame is aligned with the model's root.
        arm = np.arange(self.dof)
        self._q_is_arm = self.model.nq == self.dof and np.array_equal(self._to_model, arm)
        self._v_is_arm = self.model.nv == self.dof and np.array_equal(self._columns, arm)
        self._base_aligned = np.array_equal(self._base_rotation, np.eye(3))
        self._reference_frame = pin.LOCAL_WORLD_ALIGNED
        # Second derivatives of the hand position follow from the Jacobian alone when every
        # arm joint is revolute: d J_k / d q_j = a_j x J_k for joint j at or before joint k
        # on the chain (a_j its world axis), and the model numbers v along the chain.
        self.revolute = all(self.model.joints[self.model.getJointId(n)].shortname()
                            in _REVOLUTE for n in self.joint_names)
        self._proximal = self._columns[:, None] <= self._columns[None, :]

    @property
    def dof(self):
        return len(self.joint_names)

    @property
    def base_rotation(self):
        """Orientation (3, 3) of the base frame in the model's root frame (a copy)."""
        return self._base_rotation.copy()

    @property
    def base_translation(self):
        """Origin (3,) of the base frame in the model's root frame (a copy)."""
        return self._base_translation.copy()

    def _model_q(self, q):
        if self._q_is_arm:
            return q
        self._q[self._to_model] = q
        return self._q

    def _joints(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape != (self.dof,):
            raise ValueError(f'expected {self.dof} arm joint positions, got shape {q.shape}')
        return q

    def _to_base(self, world):
        offset = world - self._base_translation
        return offset if self._base_aligned else self._base_rotation.T @ offset

    def forward(self, q):
        """End-effector position (3,) in the base frame."""
        pin.forwardKinematics(self.model, self.data, self._model_q(self._joints(q)))
        return self._to_base(pin.updateFramePlacement(self.model, self.data,
                                                      self._ee).translation)

    def root_position_and_jacobian(self, q):
        """End-effector position (3,) and Jacobian (6, dof) in the model's root frame (rows:
        linear then angular velocity, LOCAL_WORLD_ALIGNED) for `q` a float (dof,) array (not
        checked): the per-iteration call of a solver, which folds `base_rotation` and
        `base_translation` into its own constants. See also `root_linearizer`."""
        jacobian = pin.computeFrameJacobian(self.model, self.data, self._model_q(q), self._ee,
                                            self._reference_frame)
        position = pin.updateFramePlacement(self.model, self.data, self._ee).translation
        return position, (jacobian if self._v_is_arm else jacobian[:, self._columns])

    def root_linearizer(self):
        """`root_position_and_jacobian` as a function with its lookups done once (for a
        solver's inner loop; it shares this object's Pinocchio data)."""
        if not (self._q_is_arm and self._v_is_arm):
            return self.root_position_and_jacobian
        model, data, frame, reference = self.model, self.data, self._ee, self._reference_frame
        jacobian_of, placement_of = pin.computeFrameJacobian, pin.updateFramePlacement

        def linearize(q):
            jacobian = jacobian_of(model, data, q, frame, reference)
            return placement_of(model, data, frame).translation, jacobian
        return linearize

    def weighted_position_hessian(self, jacobian, weight):
        """sum_i weight_i d^2 p_i / dq^2 (dof, dof) for the root-frame `jacobian` (6, dof) of
        `root_position_and_jacobian` and a root-frame `weight` (3,): the second-order term
        of a least-squares Hessian. Revolute arms only (see `revolute`)."""
        return self.crossed_position_hessian(jacobian[:3], jacobian[3:], cross_matrix(weight))

    def crossed_position_hessian(self, linear, angular, cross):
        """`weighted_position_hessian` from the linear and angular rows (3, dof) of the
        Jacobian and the weight w as `cross_matrix(w)`, for a caller that has them as
        arrays of its own."""
        if not self.revolute:
            raise ValueError('the position Hessian from the Jacobian needs revolute joints')
        # d(w . J_k) / dq_j = a_j . (J_k x w) for joint j at or before joint k (a_j: the
        # angular rows, J_k: the linear ones).
        mixed = angular.T @ (cross @ linear)
        return np.where(self._proximal, mixed, mixed.T)

    def position_and_jacobian(self, q):
        """End-effector position (3,) and its Jacobian (3, dof) in the base frame."""
        position, jacobian = self.root_position_and_jacobian(self._joints(q))
        jacobian = (jacobian[:3].copy() if self._base_aligned
                    else self._base_rotation.T @ jacobian[:3])
        return self._to_base(position), jacobian
