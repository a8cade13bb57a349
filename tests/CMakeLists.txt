# SPDX-License-Identifier: Apache-2.0
# One folder per component: tests/<component>/, one file per unit.
pirouette_subdirs(common image hal tracker firmware fuzz)
if(PIROUETTE_BENCH)
  pirouette_subdirs(bench)
endif()
