#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Compiler launcher (CMAKE_<LANG>_COMPILER_LAUNCHER in CMakePresets.json).
# Runs the compiler through ccache when it is installed, so repeated builds on
# one machine (developers, CI on a fresh clone in another directory) reuse
# object files. base_dir + nohashdir make the cache key independent of where
# the tree is checked out: absolute paths under the source root are rewritten
# relative to the build directory before hashing.
if command -v ccache >/dev/null 2>&1 && [ "${PIROUETTE_NO_CCACHE:-0}" != 1 ]; then
	root=$(cd "$(dirname "$0")/.." && pwd -P)
	CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root}
	CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
	export CCACHE_BASEDIR CCACHE_NOHASHDIR
	exec ccache "$@"
fi
exec "$@"
