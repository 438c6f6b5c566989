/* A third-party peer written against raw Cyclone DDS and idlc's C types of palpate's IDL,
 * with nothing of palpate in it: it takes sensor_msgs/JointState samples from
 * rt/<prefix>/in, appends 1000 to every position, and writes them to rt/<prefix>/out.
 *
 * usage: raw_cyclone_echo DOMAIN PREFIX DURATION_S   (configure loopback via CYCLONEDDS_URI)
 * Echoes for DURATION_S (so late readers still see samples); exit 0 if it echoed at least
 * 20 samples, 1 otherwise. */
#include "sensor_msgs/msg/JointState.h"

#include <dds/dds.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: raw_cyclone_echo DOMAIN PREFIX TIMEOUT_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  char in_name[256], out_name[256];
  snprintf(in_name, sizeof in_name, "rt%s/in", argv[2]);
  snprintf(out_name, sizeof out_name, "rt%s/out", argv[2]);
  const dds_time_t deadline = dds_time() + (dds_time_t)(atof(argv[3]) * 1e9);

  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) return 1;
  dds_entity_t tin = dds_create_topic(pp, &sensor_msgs_msg_dds__JointState__desc, in_name, NULL, NULL);
  dds_entity_t tout = dds_create_topic(pp, &sensor_msgs_msg_dds__JointState__desc, out_name, NULL, NULL);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t rd = dds_create_reader(pp, tin, qos, NULL);
  dds_entity_t wr = dds_create_writer(pp, tout, qos, NULL);
  dds_delete_qos(qos);
  if (tin < 0 || tout < 0 || rd < 0 || wr < 0) return 1;

  int echoed = 0;
  void* samples[1] = {NULL};
  dds_sample_info_t info;
  while (dds_time() < deadline) {
    const dds_return_t n = dds_take(rd, samples, &info, 1, 1);
    if (n > 0 && info.valid_data) {
      sensor_msgs_msg_dds__JointState_* js = samples[0];
      for (uint32_t i = 0; i < js->position._length; ++i) js->position._buffer[i] += 1000.0;
      dds_write(wr, js);
      ++echoed;
    }
    if (n > 0) dds_return_loan(rd, samples, n);
    else dds_sleepfor(DDS_MSECS(2));
  }
  dds_delete(pp);
  printf("echoed %d samples\n", echoed);
  return echoed >= 20 ? 0 : 1;
}
