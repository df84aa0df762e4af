/* p3_cyclone_peer: Cyclone DDS peer for interop tests and the benchmark. Publishes
 * deterministic samples (gen.c), subscribes and verifies/dumps them, or echoes a topic, for
 * any of the project's topic types (types.c). The last stdout line is a key=value summary. */
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "qos.h"
#include "types.h"

#define XCDR1 1 /* Fast DDS 2.9 reads and writes XCDR version 1 only */

typedef struct {
  const char *mode; /* "publish", "subscribe", "echo" */
  const p3_type_t *type;
  const char *topic, *out_topic, *profile, *qos_file;
  int domain, wait_peers, verify, dump, reuse, xcdr2;
  long count;
  uint32_t points;
  double rate_hz, timeout_s, settle_s, linger_s, hold_s;
} options_t;

typedef struct {
  long received, lost, verified, mismatches, published, write_errors;
  double bytes;
  double *lat_ms;
  size_t lat_n, lat_cap;
  dds_time_t first, last;
} stats_t;

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int sig) {
  (void)sig;
  g_stop = 1;
}

static void usage(FILE *f) {
  fprintf(f,
          "Usage: p3_cyclone_peer (--publish | --subscribe | --echo) TYPE [options]\n"
          "TYPE: %s\n"
          "  --topic NAME       topic (default: the type's topic of docs/DEVELOPING.md)\n"
          "  --out-topic NAME   echo: topic to republish on (default p3/cyclone/<topic>)\n"
          "  --profile NAME     QoS profile (default: the topic's; see src/qos.c)\n"
          "  --domain N         DDS domain id (default 0)\n"
          "  --qos FILE         Cyclone XML config (default qos/cyclone.xml or $CYCLONEDDS_URI)\n"
          "  --count N          samples to publish / to receive before exiting (default 10)\n"
          "  --points N         points per generated PointCloud (default 60000)\n"
          "  --rate HZ          publish rate, 0 = as fast as possible (default 10)\n"
          "  --wait N           peers to match before publishing/while receiving (default 1)\n"
          "  --timeout S        give up after S seconds (default 30)\n"
          "  --settle S         pause after matching before the first write (default 0.3)\n"
          "  --linger S         wait for acknowledgments up to S after the last write (default 5)\n"
          "  --hold S           publish: keep the writer alive S seconds after the last write\n"
          "                     (latched topics for late joiners; SIGINT ends it early)\n"
          "  --verify           regenerate each received sample from header.seq and compare\n"
          "                     its CDR serialization byte for byte (types with a generator)\n"
          "  --reuse            publish: generate once, only bump header.seq (benchmark)\n"
          "  --dump             print one line per received sample\n"
          "  --xcdr2            publish: offer only the XCDR2 data representation (Fast DDS\n"
          "                     2.9 readers cannot accept it: the mismatch test)\n",
          p3_type_names());
}

static int parse(int argc, char **argv, options_t *o) {
  memset(o, 0, sizeof(*o));
  o->count = 10;
  o->points = 60000;
  o->rate_hz = 10;
  o->timeout_s = 30;
  o->settle_s = 0.3;
  o->linger_s = 5;
  o->wait_peers = 1;
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEEDS_VALUE                                            \
  if (!v) {                                                    \
    fprintf(stderr, "p3_cyclone_peer: %s needs a value\n", a); \
    return 2;                                                  \
  }                                                            \
  ++i;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--publish") || !strcmp(a, "--subscribe") || !strcmp(a, "--echo")) {
      NEEDS_VALUE
      o->mode = a + 2;
      o->type = p3_find_type(v);
      if (!o->type) {
        fprintf(stderr, "p3_cyclone_peer: unknown type '%s' (one of %s)\n", v, p3_type_names());
        return 2;
      }
    } else if (!strcmp(a, "--topic")) {
      NEEDS_VALUE o->topic = v;
    } else if (!strcmp(a, "--out-topic")) {
      NEEDS_VALUE o->out_topic = v;
    } else if (!strcmp(a, "--profile")) {
      NEEDS_VALUE o->profile = v;
    } else if (!strcmp(a, "--qos")) {
      NEEDS_VALUE o->qos_file = v;
    } else if (!strcmp(a, "--domain")) {
      NEEDS_VALUE o->domain = atoi(v);
    } else if (!strcmp(a, "--count")) {
      NEEDS_VALUE o->count = atol(v);
    } else if (!strcmp(a, "--points")) {
      NEEDS_VALUE o->points = (uint32_t)atol(v);
    } else if (!strcmp(a, "--rate")) {
      NEEDS_VALUE o->rate_hz = atof(v);
    } else if (!strcmp(a, "--wait")) {
      NEEDS_VALUE o->wait_peers = atoi(v);
    } else if (!strcmp(a, "--timeout")) {
      NEEDS_VALUE o->timeout_s = atof(v);
    } else if (!strcmp(a, "--settle")) {
      NEEDS_VALUE o->settle_s = atof(v);
    } else if (!strcmp(a, "--linger")) {
      NEEDS_VALUE o->linger_s = atof(v);
    } else if (!strcmp(a, "--hold")) {
      NEEDS_VALUE o->hold_s = atof(v);
    } else if (!strcmp(a, "--verify")) {
      o->verify = 1;
    } else if (!strcmp(a, "--reuse")) {
      o->reuse = 1;
    } else if (!strcmp(a, "--dump")) {
      o->dump = 1;
    } else if (!strcmp(a, "--xcdr2")) {
      o->xcdr2 = 1;
    } else {
      fprintf(stderr, "p3_cyclone_peer: unknown argument '%s' (see --help)\n", a);
      return 2;
    }
#undef NEEDS_VALUE
  }
  if (!o->mode) {
    fprintf(stderr, "p3_cyclone_peer: give --publish, --subscribe or --echo TYPE\n");
    return 2;
  }
  if (!o->topic) o->topic = o->type->topic;
  if (!o->profile) o->profile = o->type->profile;
  if ((!strcmp(o->mode, "publish") || o->verify) && !o->type->gen) {
    fprintf(stderr,
            "p3_cyclone_peer: no generator for %s (publish/verify: pointcloud, gnssraw, "
            "pose, ephemeris)\n",
            o->type->cli_name);
    return 2;
  }
  return -1;
}

/* Sets CYCLONEDDS_URI from --qos, or from qos/cyclone.xml near the executable. */
static int setup_config(const options_t *o) {
  char path[PATH_MAX], exe[PATH_MAX], uri[2 * PATH_MAX + 8];
  if (o->qos_file) {
    if (!realpath(o->qos_file, path)) {
      fprintf(stderr, "p3_cyclone_peer: config %s not found\n", o->qos_file);
      return -1;
    }
  } else if (getenv("CYCLONEDDS_URI")) {
    return 0;
  } else {
    ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    exe[n > 0 ? n : 0] = '\0';
    char *slash = strrchr(exe, '/');
    if (slash) *slash = '\0';
    const char *cands[] = {"/../qos/cyclone.xml", "/../../qos/cyclone.xml"};
    int found = 0;
    for (int i = 0; i < 2 && !found; ++i) {
      snprintf(uri, sizeof(uri), "%s%s", exe, cands[i]);
      found = realpath(uri, path) != NULL;
    }
    if (!found) snprintf(path, sizeof(path), "%s/cyclone.xml", P3_SOURCE_QOS_DIR);
  }
  snprintf(uri, sizeof(uri), "file://%s", path);
  setenv("CYCLONEDDS_URI", uri, 1);
  return 0;
}

static double now_s(void) { return (double)dds_time() * 1e-9; }

static void add_latency(stats_t *s, double ms) {
  if (s->lat_n == s->lat_cap) {
    s->lat_cap = s->lat_cap ? 2 * s->lat_cap : 1024;
    s->lat_ms = realloc(s->lat_ms, s->lat_cap * sizeof(double));
  }
  s->lat_ms[s->lat_n++] = ms;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double percentile(double *v, size_t n, double p) {
  if (!n) return 0;
  size_t k = (size_t)(p * (double)(n - 1) + 0.5);
  return v[k];
}

/* CDR (XCDR1) serialization of a sample with the type's ops. Caller frees os->m_buffer. */
static void serialize(const p3_type_t *t, const void *sample, dds_ostream_t *os) {
  dds_ostream_init(os, 0, XCDR1);
  dds_stream_write(os, sample, t->desc->m_ops);
}

/* Compares `got` with the sample regenerated from its header.seq; 1 when identical. */
static int verify_sample(const options_t *o, const void *got, uint64_t seq, uint32_t *size) {
  const p3_type_t *t = o->type;
  void *want = calloc(1, t->size);
  t->gen(seq, o->points, want);
  dds_ostream_t a, b;
  serialize(t, got, &a);
  serialize(t, want, &b);
  *size = a.m_index;
  int same = a.m_index == b.m_index && memcmp(a.m_buffer, b.m_buffer, a.m_index) == 0;
  if (!same) {
    uint32_t k = 0;
    while (k < a.m_index && k < b.m_index && a.m_buffer[k] == b.m_buffer[k]) ++k;
    fprintf(stderr,
            "p3_cyclone_peer: seq %llu differs from the expected sample at CDR byte %u "
            "(sizes %u vs %u)\n",
            (unsigned long long)seq, k, a.m_index, b.m_index);
  }
  dds_ostream_fini(&a);
  dds_ostream_fini(&b);
  dds_sample_free(want, t->desc, DDS_FREE_ALL);
  return same;
}

static int wait_matched(dds_entity_t e, int is_writer, int n, double timeout_s) {
  double end = now_s() + timeout_s;
  while (!g_stop && now_s() < end) {
    uint32_t count = 0;
    if (is_writer) {
      dds_publication_matched_status_t st;
      if (dds_get_publication_matched_status(e, &st) == 0) count = st.current_count;
    } else {
      dds_subscription_matched_status_t st;
      if (dds_get_subscription_matched_status(e, &st) == 0) count = st.current_count;
    }
    if ((int)count >= n) return 1;
    dds_sleepfor(DDS_MSECS(10));
  }
  return 0;
}

static uint64_t header_seq(const p3_type_t *t, const void *sample) {
  const p3loam_msg_Header *h = (const p3loam_msg_Header *)((const char *)sample + t->header_offset);
  return h->seq;
}

static int run_publish(const options_t *o, dds_entity_t writer, stats_t *s) {
  const p3_type_t *t = o->type;
  void *sample = calloc(1, t->size);
  if (o->reuse) t->gen(0, o->points, sample);
  double t0 = now_s();
  for (long i = 0; i < o->count && !g_stop; ++i) {
    if (o->rate_hz > 0) {
      double due = t0 + (double)i / o->rate_hz;
      double wait = due - now_s();
      if (wait > 0) dds_sleepfor((dds_duration_t)(wait * 1e9));
    }
    if (o->reuse) {
      ((p3loam_msg_Header *)((char *)sample + t->header_offset))->seq = (uint64_t)i;
    } else {
      dds_sample_free(sample, t->desc, DDS_FREE_CONTENTS);
      memset(sample, 0, t->size);
      t->gen((uint64_t)i, o->points, sample);
    }
    dds_return_t rc = dds_write(writer, sample);
    if (rc == DDS_RETCODE_OK) {
      ++s->published;
    } else {
      ++s->write_errors;
      fprintf(stderr, "p3_cyclone_peer: write %ld failed: %s\n", i, dds_strretcode(rc));
    }
  }
  double elapsed = now_s() - t0;
  dds_wait_for_acks(writer, (dds_duration_t)(o->linger_s * 1e9));
  printf("p3_cyclone_peer published %ld\n", s->published);
  fflush(stdout);
  for (double end = now_s() + o->hold_s; !g_stop && now_s() < end;) dds_sleepfor(DDS_MSECS(20));
  s->first = 0;
  s->last = (dds_time_t)(elapsed * 1e9);
  dds_sample_free(sample, t->desc, DDS_FREE_ALL);
  return s->published == o->count ? 0 : 1;
}

/* Takes everything available; echo_writer > 0 republishes each sample. */
static void take_all(const options_t *o, dds_entity_t reader, dds_entity_t echo_writer, stats_t *s,
                     int64_t *last_seq) {
  enum { kMax = 16 };
  void *samples[kMax] = {NULL};
  dds_sample_info_t infos[kMax];
  dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[i].valid_data) continue;
    dds_time_t now = dds_time();
    add_latency(s, (double)(now - infos[i].source_timestamp) * 1e-6);
    if (!s->received) s->first = now;
    s->last = now;
    ++s->received;
    uint64_t seq = header_seq(o->type, samples[i]);
    if (*last_seq >= 0 && (int64_t)seq > *last_seq + 1) s->lost += (long)(seq - *last_seq - 1);
    *last_seq = (int64_t)seq;
    if (echo_writer > 0) {
      if (dds_write(echo_writer, samples[i]) == DDS_RETCODE_OK)
        ++s->published;
      else
        ++s->write_errors;
    }
    if (o->verify) {
      uint32_t size = 0;
      if (verify_sample(o, samples[i], seq, &size))
        ++s->verified;
      else
        ++s->mismatches;
      s->bytes += size;
    }
    if (o->dump) {
      char line[1024];
      if (o->type->dump)
        o->type->dump(samples[i], line, sizeof(line));
      else
        snprintf(line, sizeof(line), "%s seq=%llu", o->type->cli_name, (unsigned long long)seq);
      printf("%s\n", line);
    }
  }
  if (n > 0) dds_return_loan(reader, samples, n);
}

static int run_subscribe(const options_t *o, dds_entity_t reader, dds_entity_t echo_writer,
                         dds_entity_t participant, stats_t *s) {
  dds_entity_t ws = dds_create_waitset(participant);
  dds_entity_t cond = dds_create_readcondition(reader, DDS_ANY_STATE);
  dds_waitset_attach(ws, cond, 0);
  double end = now_s() + o->timeout_s;
  int64_t last_seq = -1;
  /* Tell the test when our reader knows the writer: samples written before that are lost to a
   * volatile reader (measured), so a test waits for this line before it writes. */
  if (o->wait_peers > 0 && wait_matched(reader, 0, o->wait_peers, o->timeout_s)) {
    printf("p3_cyclone_peer matched %d writer(s)\n", o->wait_peers);
    fflush(stdout);
  }
  while (!g_stop && now_s() < end && (o->count <= 0 || s->received < o->count)) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
    take_all(o, reader, echo_writer, s, &last_seq);
  }
  if (echo_writer > 0) dds_wait_for_acks(echo_writer, (dds_duration_t)(o->linger_s * 1e9));
  dds_delete(cond);
  dds_delete(ws);
  if (o->count > 0 && s->received < o->count) return 1;
  return s->mismatches ? 1 : 0;
}

static void print_summary(const options_t *o, stats_t *s) {
  /* qsort's base must not be NULL even for 0 elements (C11 7.22.5): publishers have none. */
  if (s->lat_n > 0) qsort(s->lat_ms, s->lat_n, sizeof(double), cmp_double);
  double span = (double)(s->last - s->first) * 1e-9;
  double rate = span > 0 && s->received > 1 ? (double)(s->received - 1) / span : 0;
  if (!strcmp(o->mode, "publish")) rate = span > 0 ? (double)s->published / span : 0;
  printf(
      "p3_cyclone_peer mode=%s type=%s topic=%s profile=%s received=%ld lost=%ld "
      "verified=%ld mismatches=%ld published=%ld write_errors=%ld latency_p50_ms=%.3f "
      "latency_p99_ms=%.3f latency_max_ms=%.3f rate_hz=%.2f verified_MBps=%.1f\n",
      o->mode, o->type->cli_name, o->topic, o->profile, s->received, s->lost, s->verified,
      s->mismatches, s->published, s->write_errors, percentile(s->lat_ms, s->lat_n, 0.5),
      percentile(s->lat_ms, s->lat_n, 0.99), s->lat_n ? s->lat_ms[s->lat_n - 1] : 0, rate,
      span > 0 ? s->bytes / span / 1e6 : 0);
  fflush(stdout);
}

int main(int argc, char **argv) {
  options_t o;
  int rc = parse(argc, argv, &o);
  if (rc >= 0) return rc;
  if (setup_config(&o) != 0) return 2;
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  dds_qos_t *qos = p3_profile_qos(o.profile);
  if (!qos) {
    fprintf(stderr, "p3_cyclone_peer: unknown profile '%s'\n", o.profile);
    return 2;
  }
  /* P3_DOMAIN_OFFSET shifts the domain as p3::dds::Participant does (participant.cpp). */
  const char *offset = getenv("P3_DOMAIN_OFFSET");
  if (offset && *offset) o.domain = (o.domain + atoi(offset)) % 232;
  dds_entity_t pp = dds_create_participant((dds_domainid_t)o.domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "p3_cyclone_peer: cannot create participant: %s (CYCLONEDDS_URI=%s)\n",
            dds_strretcode(pp), getenv("CYCLONEDDS_URI"));
    return 1;
  }
  dds_entity_t topic = dds_create_topic(pp, o.type->desc, o.topic, NULL, NULL);
  stats_t s;
  memset(&s, 0, sizeof(s));
  if (!strcmp(o.mode, "publish")) {
    if (o.xcdr2) {
      dds_data_representation_id_t only_xcdr2[1] = {DDS_DATA_REPRESENTATION_XCDR2};
      dds_qset_data_representation(qos, 1, only_xcdr2);
    }
    dds_entity_t w = dds_create_writer(pp, topic, qos, NULL);
    if (w < 0) {
      fprintf(stderr, "p3_cyclone_peer: cannot create the writer on %s: %s\n", o.topic,
              dds_strretcode(w));
      rc = 1;
    } else if (o.wait_peers > 0 && !wait_matched(w, 1, o.wait_peers, o.timeout_s)) {
      fprintf(stderr, "p3_cyclone_peer: no reader matched on %s within %.0f s\n", o.topic,
              o.timeout_s);
      rc = 1;
    } else {
      dds_sleepfor((dds_duration_t)(o.settle_s * 1e9));
      rc = run_publish(&o, w, &s);
    }
  } else {
    dds_entity_t echo_writer = 0;
    if (!strcmp(o.mode, "echo")) {
      char out[512];
      if (!o.out_topic) {
        const char *rest = strncmp(o.topic, "p3/", 3) == 0 ? o.topic + 3 : o.topic;
        snprintf(out, sizeof(out), "p3/cyclone/%s", rest);
        o.out_topic = out;
      }
      dds_entity_t out_topic = dds_create_topic(pp, o.type->desc, o.out_topic, NULL, NULL);
      echo_writer = dds_create_writer(pp, out_topic, qos, NULL);
    }
    dds_entity_t r = dds_create_reader(pp, topic, qos, NULL);
    if (r < 0) {
      fprintf(stderr, "p3_cyclone_peer: cannot create reader: %s\n", dds_strretcode(r));
      rc = 1;
    } else {
      rc = run_subscribe(&o, r, echo_writer, pp, &s);
    }
  }
  print_summary(&o, &s);
  free(s.lat_ms);
  dds_delete_qos(qos);
  dds_delete(pp);
  return rc;
}
