// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/ik_workspace.cc

#include "kinematics/ik/ik_workspace.h"

namespace kin {

IkWorkspace::IkWorkspace(const Model& m) : model(&m), world_T_frame(m.num_frames()) {
  tasks.reserve(4);
  columns.reserve(m.nv);
  frames.reserve(m.num_frames());
}

}  // namespace kin
