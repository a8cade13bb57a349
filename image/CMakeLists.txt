# SPDX-License-Identifier: Apache-2.0
# image: the model-image container (see docs/model-image.md).
