#include "kinematics/workspace.h"

namespace kin {

Workspace::Workspace(const Model& model)
    : nq(model.nq),
      nv(model.nv),
      world_T_frame(model.num_frames()),
      jacobian(6, model.nv),
      path(model.num_frames()),
      q_scratch(model.nq),
      v_scratch(model.nv) {
  jacobian.setZero();
  q_scratch.setZero();
  v_scratch.setZero();
}

}  // namespace kin
