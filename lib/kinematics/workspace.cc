// SPDX-License-Identifier: Apache-2.0
#include "kinematics/workspace.h"

namespace kin {

Workspace::Workspace(const Model& model)
    : nq(model.nq), nv(model.nv), world_T_frame(model.num_frames()), path(model.num_frames()) {}

}  // namespace kin
