/* Guest instructions executed under QEMU's user-mode emulator, counted by a
 * TCG plugin (make bench-instr-arm64, bench/instr_qemu.py):
 *
 *   qemu-aarch64 -L /usr/aarch64-linux-gnu \
 *     -plugin build-arm64-bench/libqemu_insn_count.so,out=FILE PROGRAM ARGS...
 *
 * writes "instructions N" to FILE when the program exits: N is every guest
 * instruction executed, from the dynamic loader's first to exit(). Each
 * translated block adds its instruction count to one counter each time it
 * runs (an inline add, no call), as QEMU's own tests/plugin/insn.c does in
 * its block mode. A block left in the middle by a fault would count whole;
 * the programs measured here take none. Debian's qemu-user is built with
 * plugin support but ships no plugin, hence this one.
 *
 * QEMU 7.2's plugin interface (API version 1) is C and small; the few
 * declarations used are written out below rather than taken from QEMU's
 * source tree (include/qemu/qemu-plugin.h), which Debian does not package.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
typedef struct qemu_info_t qemu_info_t;  /* not read */
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };

typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op, void *ptr,
                                              uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

#define EXPORT __attribute__((visibility("default")))

EXPORT int qemu_plugin_version = 1;

static uint64_t executed; /* user mode, one guest thread: no atomics needed */
static const char *out_path;

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &executed,
                                           (uint64_t)qemu_plugin_tb_n_insns(tb));
}

static void report_at_exit(qemu_plugin_id_t id, void *userdata) {
  (void)id;
  (void)userdata;
  char line[64];
  snprintf(line, sizeof line, "instructions %" PRIu64 "\n", executed);
  if (out_path) {
    FILE *f = fopen(out_path, "w");
    if (f) {
      fputs(line, f);
      fclose(f);
      return;
    }
  }
  qemu_plugin_outs(line);
}

EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
  (void)info;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "out=", 4) == 0) {
      out_path = argv[i] + 4;
    } else {
      fprintf(stderr, "qemu_insn_count: unknown argument %s (expected out=FILE)\n", argv[i]);
      return 1;
    }
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, report_at_exit, NULL);
  return 0;
}
