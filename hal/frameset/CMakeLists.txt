# SPDX-License-Identifier: Apache-2.0
# Frame-set assembly: one frame per camera per trigger edge, with a timeout
# that leaves a partial set marked as such. Backend-agnostic (any Camera,
# any Trigger).
pirouette_component(NAME hal_frameset
  SOURCES src/assembler.cpp
  PUBLIC_LIBS hal)
