# SPDX-License-Identifier: Apache-2.0
# tracker: runtime parts build for the box; mocap and learn are host-only.
pirouette_subdirs(body model evidence core)
if(PIROUETTE_HOST_TOOLS)
  pirouette_subdirs(mocap learn)
endif()
