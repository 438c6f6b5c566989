/* A third-party depth-sensor driver written against raw Cyclone DDS and idlc's C types of
 * the IDL, with nothing of palpate in it: it publishes an organized sensor_msgs/PointCloud2
 * of a tilted plane seen by a pinhole camera (z = 0.2 + 0.1·x in its frame, 64 × 48 points, fields x y z FLOAT32
 * plus an extra "intensity", point_step 16, a few NaN pixels) on rt<prefix>/points with
 * ROS 2's sensor-data QoS, and reads back the palpate_msgs/SceneMesh that perception makes
 * of it on rt<prefix>/scene_mesh (reliable, transient-local), also with raw Cyclone.
 *
 * usage: raw_cyclone_cloud DOMAIN PREFIX DURATION_S   (configure loopback via CYCLONEDDS_URI)
 * Prints "mesh: T triangles, V vertices, max plane error E mm, frame F, stamp_ok S" for the
 * newest mesh and exits 0 if one arrived, 1 otherwise. */
#include "palpate_msgs/msg/SceneMesh.h"
#include "sensor_msgs/msg/PointCloud2.h"

#include <dds/dds.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { W = 64, H = 48, STEP = 16 };

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: raw_cyclone_cloud DOMAIN PREFIX DURATION_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  char points_name[256], mesh_name[256];
  snprintf(points_name, sizeof points_name, "rt%s/points", argv[2]);
  snprintf(mesh_name, sizeof mesh_name, "rt%s/scene_mesh", argv[2]);
  const dds_time_t end = dds_time() + (dds_time_t)(atof(argv[3]) * 1e9);

  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) return 1;
  dds_entity_t tp = dds_create_topic(pp, &sensor_msgs_msg_dds__PointCloud2__desc, points_name, NULL, NULL);
  dds_entity_t tm = dds_create_topic(pp, &palpate_msgs_msg_dds__SceneMesh__desc, mesh_name, NULL, NULL);
  dds_qos_t* sensor = dds_create_qos(); /* rmw_qos_profile_sensor_data */
  dds_qset_reliability(sensor, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(sensor, DDS_HISTORY_KEEP_LAST, 5);
  dds_qos_t* latched = dds_create_qos();
  dds_qset_reliability(latched, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(latched, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(latched, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t wr = dds_create_writer(pp, tp, sensor, NULL);
  dds_entity_t rd = dds_create_reader(pp, tm, latched, NULL);
  dds_delete_qos(sensor);
  dds_delete_qos(latched);
  if (tp < 0 || tm < 0 || wr < 0 || rd < 0) return 1;

  /* The cloud: organized, the sensor frame's z forward. */
  static const char* names[4] = {"x", "y", "z", "intensity"};
  sensor_msgs_msg_dds__PointField_ fields[4];
  for (int k = 0; k < 4; ++k) {
    fields[k].name = (char*)names[k];
    fields[k].offset = (uint32_t)(4 * k);
    fields[k].datatype = 7; /* FLOAT32 */
    fields[k].count = 1;
  }
  static uint8_t data[W * H * STEP];
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      /* A pinhole camera (f = 100 px) looking at the plane: each pixel's ray hits it at
       * depth z = 0.2 / (1 − 0.1·a), a = (u − cx) / f. */
      const double a = (u - (W - 1) / 2.0) / 100.0, b = (v - (H - 1) / 2.0) / 100.0;
      const double z = 0.2 / (1 - 0.1 * a);
      float p[4];
      p[0] = (float)(a * z);
      p[1] = (float)(b * z);
      p[2] = (float)z;
      p[3] = (float)(u + v);
      if ((u * 7 + v * 3) % 97 == 0) p[0] = p[1] = p[2] = NAN; /* no return */
      memcpy(data + (v * W + u) * STEP, p, sizeof p);
    }
  sensor_msgs_msg_dds__PointCloud2_ cloud;
  memset(&cloud, 0, sizeof cloud);
  cloud.header.frame_id = "third_party_camera";
  cloud.height = H;
  cloud.width = W;
  cloud.fields._buffer = fields;
  cloud.fields._length = cloud.fields._maximum = 4;
  cloud.fields._release = false;
  cloud.is_bigendian = false;
  cloud.point_step = STEP;
  cloud.row_step = W * STEP;
  cloud.data._buffer = data;
  cloud.data._length = cloud.data._maximum = sizeof data;
  cloud.data._release = false;
  cloud.is_dense = false;

  int sent = 0, meshes = 0;
  long triangles = 0, vertices = 0;
  double max_error = 0;
  char frame[128] = "";
  int stamp_ok = 0;
  dds_time_t first_stamp = 0, next_send = 0;
  void* samples[1] = {NULL};
  dds_sample_info_t info;
  while (dds_time() < end) {
    if (dds_time() >= next_send) {
      const dds_time_t now = dds_time();
      if (!first_stamp) first_stamp = now;
      cloud.header.stamp.sec = (int32_t)(now / DDS_NSECS_IN_SEC);
      cloud.header.stamp.nanosec = (uint32_t)(now % DDS_NSECS_IN_SEC);
      if (dds_write(wr, &cloud) == DDS_RETCODE_OK) ++sent;
      next_send = now + DDS_MSECS(100); /* 10 Hz */
    }
    const dds_return_t n = dds_take(rd, samples, &info, 1, 1);
    if (n > 0 && info.valid_data) {
      const palpate_msgs_msg_dds__SceneMesh_* m = samples[0];
      ++meshes;
      triangles = (long)m->mesh.triangles._length;
      vertices = (long)m->mesh.vertices._length;
      max_error = 0;
      for (uint32_t i = 0; i < m->mesh.vertices._length; ++i) {
        const geometry_msgs_msg_dds__Point_* q = &m->mesh.vertices._buffer[i];
        const double e = fabs(q->z - (0.2 + 0.1 * q->x));
        if (e > max_error) max_error = e;
      }
      snprintf(frame, sizeof frame, "%s", m->header.frame_id);
      const dds_time_t stamp = (dds_time_t)m->header.stamp.sec * DDS_NSECS_IN_SEC + m->header.stamp.nanosec;
      stamp_ok = stamp >= first_stamp && stamp <= dds_time(); /* one of our clouds' stamps */
    }
    if (n > 0) dds_return_loan(rd, samples, n);
    else dds_sleepfor(DDS_MSECS(5));
  }
  dds_delete(pp);
  printf("sent %d clouds, got %d meshes\n", sent, meshes);
  printf("mesh: %ld triangles, %ld vertices, max plane error %.4f mm, frame %s, stamp_ok %d\n", triangles, vertices,
         max_error * 1e3, frame, stamp_ok);
  return meshes > 0 ? 0 : 1;
}
