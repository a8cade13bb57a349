# SPDX-License-Identifier: Apache-2.0
pirouette_subdirs(body mocap learn model evidence core)
