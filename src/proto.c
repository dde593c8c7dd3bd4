/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 protocol codec: PA10 servo-driver payloads and the ARCNET
 * short-packet page. Pure functions over caller buffers: no state, no
 * allocation, no I/O. Every multi-byte field is big-endian.
 *
 * Invariants (docs/security.md): a decoder reads only buf[0 .. len-1], an
 * encoder writes only buf[0 .. cap-1], and every input either decodes or
 * yields one negative pa10_err.
 *
 * The loops over the seven axis slots carry `#pragma GCC unroll 7` (GCC
 * and Clang): the C command and its reply are coded every cycle, on both
 * ends of the link, and unrolled each slot has its own constant offsets.
 */
#include <pa10/proto.h>

#include "units.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* ---- big-endian helpers ------------------------------------------------ */

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)(v & 0xFFu);
}

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFu);
    p[2] = (uint8_t)((v >> 8) & 0xFFu);
    p[3] = (uint8_t)(v & 0xFFu);
}

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(((unsigned)p[0] << 8) | (unsigned)p[1]);
}

static uint32_t get32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) |
           (uint32_t)p[3];
}

/* Two's-complement reinterpretation without implementation-defined casts. */
static int16_t s16(uint16_t v)
{
    return v <= 0x7FFFu ? (int16_t)v : (int16_t)(-(int32_t)(0x10000u - (uint32_t)v));
}

static int32_t s32(uint32_t v)
{
    if (v <= 0x7FFFFFFFu)
        return (int32_t)v;
    /* v - 2^32, computed as -(2^32 - v) with 2^32 - v in 1..2^31. */
    return (int32_t)(-(int64_t)(0x100000000ull - (uint64_t)v));
}

static uint16_t u16(int16_t v)
{
    return (uint16_t)v; /* modulo 2^16, well defined */
}

static uint32_t u32(int32_t v)
{
    return (uint32_t)v; /* modulo 2^32, well defined */
}

/* ---- payload offsets --------------------------------------------------- */

#define OFF_SEQ 0
#define OFF_CMD 1
#define OFF_DATA 2

#define C_SLOT 6     /* bytes per axis in a C command */
#define C_TRAILER 44 /* trailing word of a C command */

#define R_SLOT 10         /* bytes per axis in a C reply */
#define R_CPU_STATUS 72   /* comm-CPU status word */
#define R_DIN 74          /* digital inputs (84-byte form) */
#define R_AIN 76          /* 4 analog inputs (84-byte form) */

/* ---- host side --------------------------------------------------------- */

int pa10_encode_c(uint8_t *buf, size_t cap, const pa10_cmd_c_t *cmd)
{
    if (buf == NULL || cmd == NULL || cmd->seq > PA10_SEQ_MAX)
        return PA10_EINVAL;
    if (cap < PA10_LEN_C)
        return PA10_ENOSPC;
    buf[OFF_SEQ] = cmd->seq;
    buf[OFF_CMD] = (uint8_t)PA10_CMD_CONTROL;
#pragma GCC unroll 7
    for (size_t i = 0; i < PA10_AXES; i++) {
        uint8_t *p = buf + OFF_DATA + C_SLOT * i;
        put16(p, cmd->axis[i].word);
        put16(p + 2, u16(cmd->axis[i].torque));
        put16(p + 4, u16(cmd->axis[i].speed));
    }
    put16(buf + C_TRAILER, cmd->trailer);
    return PA10_LEN_C;
}

static bool is_short_cmd(char cmd)
{
    return cmd == PA10_CMD_START || cmd == PA10_CMD_END || cmd == PA10_CMD_BRAKE_FREE;
}

int pa10_encode_short(uint8_t *buf, size_t cap, uint8_t seq, char cmd)
{
    if (buf == NULL || seq > PA10_SEQ_MAX)
        return PA10_EINVAL;
    if (!is_short_cmd(cmd))
        return PA10_ECMD;
    if (cap < PA10_LEN_SHORT)
        return PA10_ENOSPC;
    buf[OFF_SEQ] = seq;
    buf[OFF_CMD] = (uint8_t)cmd;
    return PA10_LEN_SHORT;
}

int pa10_encode_a(uint8_t *buf, size_t cap, uint8_t seq, uint16_t axis_number)
{
    if (buf == NULL || seq > PA10_SEQ_MAX)
        return PA10_EINVAL;
    if (cap < PA10_LEN_A)
        return PA10_ENOSPC;
    buf[OFF_SEQ] = seq;
    buf[OFF_CMD] = (uint8_t)PA10_CMD_ALARM_CLEAR;
    put16(buf + OFF_DATA, axis_number);
    return PA10_LEN_A;
}

int pa10_decode_c_reply(const uint8_t *buf, size_t len, uint8_t expect_seq,
                        pa10_reply_c_t *out)
{
    if (buf == NULL || out == NULL)
        return PA10_EINVAL;
    if (len < PA10_LEN_C_REPLY)
        return PA10_ESHORT;
    if (buf[OFF_CMD] != (uint8_t)PA10_CMD_CONTROL)
        return PA10_ECMD;
    if (len > PA10_LEN_C_REPLY_EXT)
        return PA10_ELONG;
    if (len != PA10_LEN_C_REPLY && len != PA10_LEN_C_REPLY_EXT)
        return PA10_ELENGTH;
    if (buf[OFF_SEQ] != expect_seq)
        return PA10_ESEQ;

    /* Every field is written (no memset of the whole struct: this runs
     * every cycle); the inputs are 0 in the 74-byte form. */
    out->seq = buf[OFF_SEQ];
#pragma GCC unroll 7
    for (size_t i = 0; i < PA10_AXES; i++) {
        const uint8_t *p = buf + OFF_DATA + R_SLOT * i;
        out->axis[i].status = get16(p);
        out->axis[i].angle = s32(get32(p + 2));
        out->axis[i].speed = s16(get16(p + 6));
        out->axis[i].torque = s16(get16(p + 8));
    }
    out->cpu_status = get16(buf + R_CPU_STATUS);
    out->has_inputs = len == PA10_LEN_C_REPLY_EXT;
    out->din = 0;
    memset(out->ain, 0, sizeof out->ain);
    if (out->has_inputs) {
        out->din = get16(buf + R_DIN);
        for (size_t k = 0; k < 4; k++)
            out->ain[k] = get16(buf + R_AIN + 2 * k);
    }
    return PA10_OK;
}

int pa10_decode_short_reply(const uint8_t *buf, size_t len, uint8_t expect_seq, char cmd)
{
    if (buf == NULL || (!is_short_cmd(cmd) && cmd != PA10_CMD_ALARM_CLEAR))
        return PA10_EINVAL;
    if (len < PA10_LEN_SHORT)
        return PA10_ESHORT;
    if (buf[OFF_CMD] != (uint8_t)cmd)
        return PA10_ECMD;
    if (len > (cmd == PA10_CMD_ALARM_CLEAR ? (size_t)PA10_LEN_MAX : (size_t)PA10_LEN_SHORT))
        return PA10_ELONG;
    if (buf[OFF_SEQ] != expect_seq)
        return PA10_ESEQ;
    return PA10_OK;
}

/* ---- servo side -------------------------------------------------------- */

int pa10_decode_cmd(const uint8_t *buf, size_t len, pa10_cmd_t *out)
{
    if (buf == NULL || out == NULL)
        return PA10_EINVAL;
    if (len < PA10_LEN_SHORT)
        return PA10_ESHORT;

    size_t need;
    char cmd = (char)buf[OFF_CMD];
    switch (cmd) {
    case PA10_CMD_START:
    case PA10_CMD_END:
    case PA10_CMD_BRAKE_FREE:
        need = PA10_LEN_SHORT;
        break;
    case PA10_CMD_ALARM_CLEAR:
        need = PA10_LEN_A;
        break;
    case PA10_CMD_CONTROL:
        need = PA10_LEN_C;
        break;
    default:
        return PA10_ECMD;
    }
    /* Data after the two header bytes comes in 16-bit words. */
    if ((len - OFF_DATA) % 2u != 0)
        return PA10_ELENGTH;
    if (len < need)
        return PA10_ESHORT;
    if (len > need)
        return PA10_ELONG;

    memset(out, 0, sizeof *out);
    out->seq = buf[OFF_SEQ];
    out->cmd = cmd;
    if (cmd == PA10_CMD_ALARM_CLEAR) {
        out->axis = get16(buf + OFF_DATA);
    } else if (cmd == PA10_CMD_CONTROL) {
        out->c.seq = buf[OFF_SEQ];
#pragma GCC unroll 7
        for (size_t i = 0; i < PA10_AXES; i++) {
            const uint8_t *p = buf + OFF_DATA + C_SLOT * i;
            out->c.axis[i].word = get16(p);
            out->c.axis[i].torque = s16(get16(p + 2));
            out->c.axis[i].speed = s16(get16(p + 4));
        }
        out->c.trailer = get16(buf + C_TRAILER);
    }
    return PA10_OK;
}

int pa10_encode_c_reply(uint8_t *buf, size_t cap, const pa10_reply_c_t *r)
{
    if (buf == NULL || r == NULL)
        return PA10_EINVAL;
    size_t n = r->has_inputs ? PA10_LEN_C_REPLY_EXT : PA10_LEN_C_REPLY;
    if (cap < n)
        return PA10_ENOSPC;
    buf[OFF_SEQ] = r->seq;
    buf[OFF_CMD] = (uint8_t)PA10_CMD_CONTROL;
#pragma GCC unroll 7
    for (size_t i = 0; i < PA10_AXES; i++) {
        uint8_t *p = buf + OFF_DATA + R_SLOT * i;
        put16(p, r->axis[i].status);
        put32(p + 2, u32(r->axis[i].angle));
        put16(p + 6, u16(r->axis[i].speed));
        put16(p + 8, u16(r->axis[i].torque));
    }
    put16(buf + R_CPU_STATUS, r->cpu_status);
    if (r->has_inputs) {
        put16(buf + R_DIN, r->din);
        for (size_t k = 0; k < 4; k++)
            put16(buf + R_AIN + 2 * k, r->ain[k]);
    }
    return (int)n;
}

/* ---- ARCNET short-packet page ----------------------------------------- */

#define PAGE_SID 0
#define PAGE_DID 1
#define PAGE_COUNT 2
#define PAGE_COUNT_MIN 3 /* 256 - PA10_LEN_MAX */

int pa10_page_encode(uint8_t *page, size_t cap, uint8_t sid, uint8_t did,
                     const uint8_t *payload, size_t n)
{
    if (page == NULL || payload == NULL)
        return PA10_EINVAL;
    if (n == 0 || n > PA10_LEN_MAX)
        return PA10_ELENGTH;
    if (cap < PA10_PAGE_SIZE)
        return PA10_ENOSPC;
    size_t count = PA10_PAGE_SIZE - n;
    /* memmove first: the payload may already sit inside the page. */
    memmove(page + count, payload, n);
    memset(page + PAGE_COUNT_MIN, 0, count - PAGE_COUNT_MIN);
    page[PAGE_SID] = sid;
    page[PAGE_DID] = did;
    page[PAGE_COUNT] = (uint8_t)count;
    return PA10_PAGE_SIZE;
}

int pa10_page_decode(const uint8_t *page, size_t len, uint8_t *sid, uint8_t *did,
                     const uint8_t **payload, size_t *n)
{
    if (page == NULL || sid == NULL || did == NULL || payload == NULL || n == NULL)
        return PA10_EINVAL;
    if (len < PA10_PAGE_SIZE)
        return PA10_ESHORT;
    if (len > PA10_PAGE_SIZE)
        return PA10_ELONG;
    unsigned count = page[PAGE_COUNT];
    if (count < PAGE_COUNT_MIN)
        return PA10_ECOUNT;
    *sid = page[PAGE_SID];
    *did = page[PAGE_DID];
    *payload = page + count;
    *n = PA10_PAGE_SIZE - (size_t)count;
    return PA10_OK;
}

/* ---- units ------------------------------------------------------------ */

/* The conversions themselves are in units.h (inline, for the cycle's path too). */

int32_t pa10_angle_to_counts(double rad)
{
    return units_angle_to_counts(rad);
}

double pa10_counts_to_angle(int32_t counts)
{
    return units_counts_to_angle(counts);
}

int16_t pa10_speed_to_counts(double rad_s)
{
    return units_speed_to_counts(rad_s);
}

double pa10_counts_to_speed(int16_t counts)
{
    return units_counts_to_speed(counts);
}

int16_t pa10_torque_to_counts(double nm, double rated_nm)
{
    if (!(rated_nm > 0.0)) /* also catches NaN */
        return 0;
    return units_torque_to_counts(nm, rated_nm);
}

double pa10_counts_to_torque(int16_t counts, double rated_nm)
{
    return units_counts_to_torque(counts, rated_nm);
}

/* ---- status and alarm names ------------------------------------------- */

/*
 * The one table of status-word bits and alarm codes, for both the axis and
 * the comm-CPU word. Bit entries come in ascending bit order per kind
 * (pa10_status_names reports in table order).
 *
 * Switch polarity, assumed by libpa10 and stated only here and in
 * docs/protocol.md (not confirmed on hardware):
 *   comm-CPU 0x0001 set = dead-man switch closed = held by the operator;
 *   comm-CPU 0x0008 set = emergency-stop switch open = pressed;
 *   comm-CPU 0x1000 set = teaching switch closed;
 *   comm-CPU 0x2000 set = limit switch open = tripped.
 */
enum { ENTRY_BIT = 0, ENTRY_CODE = 1 };

struct name_entry {
    uint8_t kind;    /* pa10_word_kind_t */
    uint8_t is_code; /* ENTRY_CODE: value is an alarm code; ENTRY_BIT: a bit mask */
    uint16_t value;
    const char *name;
};

static const struct name_entry names_table[] = {
    /* axis status word: flag bits */
    {PA10_WORD_AXIS, ENTRY_BIT, PA10_AX_LIMIT_POS, "positive limit"},
    {PA10_WORD_AXIS, ENTRY_BIT, PA10_AX_LIMIT_NEG, "negative limit"},
    {PA10_WORD_AXIS, ENTRY_BIT, PA10_AX_UNCONTROLLABLE, "servo uncontrollable"},
    {PA10_WORD_AXIS, ENTRY_BIT, PA10_AX_SERVO_OFF, "servo power off"},
    /* axis status word: alarm codes (bits 4..11) */
    {PA10_WORD_AXIS, ENTRY_CODE, 0x00u, "none"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_SHARED_MEMORY, "shared memory"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_EEPROM, "eeprom"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_CPU, "cpu"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_VELOCITY_DEVIATION, "velocity deviation"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_RESOLVER_DEVIATION, "resolver deviation"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_POSITION_LIMIT, "position limit exceeded"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_MOTOR_TORQUE, "motor torque"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_IPM, "ipm"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_BRAKE_SHORT, "brake short circuit"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_MOTOR_RESOLVER_SHORT, "motor-side resolver short"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_GEAR_RESOLVER_SHORT, "gear-side resolver short"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_OVER_CURRENT, "over-current"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_OVER_VELOCITY, "over-velocity"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_UNKNOWN_CPU, "unknown cpu anomaly"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_ESTOP, "emergency-stop switch"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_DEADMAN, "dead-man switch off"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_LIMIT_SWITCH, "limit switch"},
    {PA10_WORD_AXIS, ENTRY_CODE, PA10_ALARM_COMM_TIMEOUT, "communication time-out"},
    /* comm-CPU status word: flag bits (polarity: see above) */
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_DEADMAN_CLOSED, "dead-man switch closed"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_PSU_TEMP, "power-supply temperature"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_100V_ON, "100-volt output on"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_ESTOP_OPEN, "emergency-stop switch open"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_TEACH_CLOSED, "teaching switch closed"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_LIMIT_OPEN, "limit switch open"},
    {PA10_WORD_CPU, ENTRY_BIT, PA10_CPU_UNCONTROLLABLE, "uncontrollable"},
    /* comm-CPU status word: alarm codes (bits 4..11) */
    {PA10_WORD_CPU, ENTRY_CODE, 0x00u, "none"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_EEPROM, "eeprom"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_ARCNET_INIT, "arcnet initialisation"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_CPU, "cpu"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_HOST_TIMEOUT,
     "upper-controller communication time-out"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_POWER_TEMP, "power temperature"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_100V, "100-volt output"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_UNKNOWN, "unknown anomaly"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_ESTOP, "emergency stop"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_DEADMAN, "dead-man switch"},
    {PA10_WORD_CPU, ENTRY_CODE, PA10_CPU_ALARM_LIMIT_SWITCH, "limit switch"},
};

#define NAMES_COUNT (sizeof names_table / sizeof names_table[0])

const char *pa10_alarm_name(pa10_word_kind_t kind, unsigned code)
{
    for (size_t i = 0; i < NAMES_COUNT; i++) {
        const struct name_entry *e = &names_table[i];
        if (e->kind == (unsigned)kind && e->is_code == ENTRY_CODE && e->value == code)
            return e->name;
    }
    return NULL;
}

size_t pa10_status_names(pa10_word_kind_t kind, uint16_t word, const char **names,
                         size_t cap)
{
    unsigned flags = (unsigned)word & ~0x0FF0u; /* drop the alarm code field */
    size_t count = 0;
    for (size_t i = 0; i < NAMES_COUNT; i++) {
        const struct name_entry *e = &names_table[i];
        if (e->kind != (unsigned)kind || e->is_code != ENTRY_BIT || (flags & e->value) == 0)
            continue;
        if (names != NULL && count < cap)
            names[count] = e->name;
        count++;
    }
    return count;
}
