"""Forward kinematics and the position Jacobian of one arm of a URDF, with Pinocchio.

Every joint that is not an arm joint is locked at its neutral value (a reduced
model), so the solver works on the arm alone, in the order the robot profile names
the joints. Positions are expressed in the profile's base frame (e.g. Pepper's torso),
which must not move with the arm.
"""
from pathlib import Path

import numpy as np
import pinocchio as pin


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

    @property
    def dof(self):
        return len(self.joint_names)

    def _model_q(self, q):
        self._q[self._to_model] = q
        return self._q

    def forward(self, q):
        """End-effector position (3,) in the base frame."""
        pin.forwardKinematics(self.model, self.data, self._model_q(q))
        world = pin.updateFramePlacement(self.model, self.data, self._ee).translation
        return self._base_rotation.T @ (world - self._base_translation)

    def position_and_jacobian(self, q):
        """End-effector position (3,) and its Jacobian (3, dof) in the base frame."""
        jacobian = pin.computeFrameJacobian(self.model, self.data, self._model_q(q), self._ee,
                                            pin.LOCAL_WORLD_ALIGNED)
        world = pin.updateFramePlacement(self.model, self.data, self._ee).translation
        rotation_t = self._base_rotation.T
        return (rotation_t @ (world - self._base_translation),
                rotation_t @ jacobian[:3, self._columns])
