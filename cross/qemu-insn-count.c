/* A qemu-user TCG plugin that counts the guest instructions a program executes, for the
 * per-frame costs of docs/benchmarks.md on arm64 and armhf (cross/count-insns.sh):
 *
 *   qemu-aarch64 -plugin libqemu-insn-count.so,out=FILE -L SYSROOT PROGRAM ...
 *
 * writes "instructions N" to FILE (stderr without out=) when the program exits. Every
 * translated block adds its instruction count to one 64-bit counter each time it runs (an
 * inline add, no callback). The programs measured run their frames in one thread; with more
 * threads the inline adds of different vCPUs could race and lose counts. Built against
 * qemu-plugin.h of Debian's qemu source package (the plugin API of the qemu-user that runs it). */
#include <qemu-plugin.h>

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

QEMU_PLUGIN_EXPORT int qemu_plugin_version = QEMU_PLUGIN_VERSION;

static uint64_t executed;
static char out_path[4096];

static void on_translation(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &executed,
                                           qemu_plugin_tb_n_insns(tb));
}

static void on_exit_(qemu_plugin_id_t id, void *data) {
  (void)id;
  (void)data;
  char line[64];
  snprintf(line, sizeof line, "instructions %" PRIu64 "\n", executed);
  FILE *f = out_path[0] ? fopen(out_path, "w") : NULL;
  if (f) {
    fputs(line, f);
    fclose(f);
  } else {
    qemu_plugin_outs(line);
  }
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
                                           char **argv) {
  (void)info;
  for (int i = 0; i < argc; ++i)
    if (strncmp(argv[i], "out=", 4) == 0) snprintf(out_path, sizeof out_path, "%s", argv[i] + 4);
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translation);
  qemu_plugin_register_atexit_cb(id, on_exit_, NULL);
  return 0;
}
