// SPDX-License-Identifier: Apache-2.0
// A QEMU TCG plugin that counts the guest instructions a qemu-user run
// executes (Debian's qemu-user has plugin support but ships no plugins, and
// no qemu-plugin.h: the few entry points used are declared here, QEMU 7.2's
// plugin API version 1). Prints `insns N` to stderr at exit.
//
//   cc -O2 -shared -fPIC -o build/qemu-insn-count.so toolchain/qemu/insn_count.c
//   qemu-aarch64 -L / -plugin build/qemu-insn-count.so PROGRAM ARGS...
//
// The count is one inline add per executed translation block (its number of
// instructions); guest threads share the counter without atomics, so with
// several busy threads it may undercount slightly (the replay board's frame
// loop runs on one thread). docs/firmware.md has the per-frame figures.
#include <inttypes.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

extern void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
extern size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
extern void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op, void *ptr,
						     uint64_t imm);
extern void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t insns;

static void onTranslate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
	(void)id;
	qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &insns, qemu_plugin_tb_n_insns(tb));
}

static void onExit(qemu_plugin_id_t id, void *p)
{
	(void)id;
	(void)p;
	fprintf(stderr, "insns %" PRIu64 "\n", insns);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
							       char **argv)
{
	(void)info;
	(void)argc;
	(void)argv;
	qemu_plugin_register_vcpu_tb_trans_cb(id, onTranslate);
	qemu_plugin_register_atexit_cb(id, onExit, NULL);
	return 0;
}
