# SPDX-License-Identifier: Apache-2.0
# buf module: the meshadapt API. `buf lint` with the default (STANDARD) rules; run proto/lint.sh.
version: v2
lint:
  use:
    - STANDARD
breaking:
  use:
    - FILE
