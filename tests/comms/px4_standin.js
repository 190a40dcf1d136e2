// A PX4 stand-in on node-mavlink, for the offboard client's tests (and later
// SITL): what fpr-drone expects of PX4 on a MAVLink 2 UDP link, written from
// PX4's documented rules (PROTOCOLS.md), not from our codec.
//   node px4_standin.js NODE_MODULES PORT [options]
// It sends to 127.0.0.1:PORT (as PX4 SITL sends to 14540 + i) and answers
// whoever speaks to it. Options:
//   --sysid N          its MAV_SYS_ID (1)
//   --loss-timeout S   COM_OF_LOSS_T: leaves OFFBOARD when the last setpoint is older (1.0)
//   --drift-ppm P      its boot clock runs fast by P ppm (0)
//   --key PASSPHRASE   signs all it sends with SHA-256(PASSPHRASE) and drops every frame
//                      received without a right, fresh signature
//   --duration S       exits after S seconds (60)
//   --position         it has a local position estimate: it arms in any mode (without, the
//                      default, PX4 arms only in OFFBOARD on a running stream: POSCTL's
//                      requirements fail, commander ModeChecks)
// Its land detector (no physics): disarmed is landed; armed, a setpoint thrust at or below
// 0.15 for 1 s, or 1 s in its AUTO.LAND failsafe, is landed; it streams EXTENDED_SYS_STATE
// (1 Hz, or as asked) and refuses a disarm that is not forced unless landed, as PX4 does.
//   --record FILE      writes every SET_ATTITUDE_TARGET received (q w x y z in NED/FRD, thrust) at the end
//   --still            level and at rest (no body rates, no velocity) instead of the fixed attitude
//   --imu DIR          the attitude, body rates and velocity of a sequence dataset's imu.csv
//                      (our frames, converted to PX4's here), replayed in real time from the first
//                      frame the companion sends, with the dataset's first frame at that instant
//                      (fpr-drone starts a sequence camera when it first hears the autopilot, and
//                      answers at once)
// On SIGTERM (or at the end) it prints one JSON line of what it saw.
const path = require('path');
const dgram = require('dgram');
const fs = require('fs');
const { PassThrough } = require('stream');
const nm = require(path.resolve(process.argv[2], 'node-mavlink'));
const { MavLinkProtocolV2, MavLinkPacketSplitter, MavLinkPacketParser, MavLinkPacketSignature, minimal, common } = nm;
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };

const port = Number(process.argv[3]);
const opt = { sysid: 1, lossTimeout: 1.0, driftPpm: 0, key: null, duration: 60, still: false, imu: null, record: null,
  position: false };
for (let k = 4; k < process.argv.length; k += 2) {
  const v = process.argv[k + 1];
  switch (process.argv[k]) {
    case '--sysid': opt.sysid = Number(v); break;
    case '--loss-timeout': opt.lossTimeout = Number(v); break;
    case '--drift-ppm': opt.driftPpm = Number(v); break;
    case '--key': opt.key = MavLinkPacketSignature.key(v); break;
    case '--duration': opt.duration = Number(v); break;
    case '--still': opt.still = true; k -= 1; break;  // a flag: level, no rotation
    case '--imu': opt.imu = v; break;
    case '--record': opt.record = v; break;
    case '--position': opt.position = true; k -= 1; break;
    default: console.error('unknown option ' + process.argv[k]); process.exit(2);
  }
}

const start = process.hrtime.bigint();
// PX4's boot clock (hrt_absolute_time), in ns, drifting.
function bootNs() {
  const t = Number(process.hrtime.bigint() - start);
  return BigInt(Math.round(t * (1 + opt.driftPpm * 1e-6)));
}
const nowS = () => Number(process.hrtime.bigint() - start) * 1e-9;

const recorded = [];
const seen = {
  frames: 0, rejected_signature: 0, replayed: 0, setpoints: 0, bad_type_mask: 0, wrong_target: 0,
  heartbeats: 0, companion_type: null, commands: {}, acks: {}, last_q: null, last_thrust: null,
  offboard_entered: 0, offboard_lost: 0, armed_ever: false, timesync_answered: 0, intervals: {},
  signing_setups: 0, arm_denied: 0, disarm_denied: 0, disarmed_in_air: 0,
};
const state = { armed: false, mode: 3, sub: 0, peer: null, intervals: {}, setpointTimes: [], landed: true,
  maybeLandedSince: null };
const MAIN_OFFBOARD = 6, MAIN_AUTO = 4, SUB_AUTO_LAND = 6, MAIN_POSCTL = 3;

const socket = dgram.createSocket('udp4');
let protocol = new MavLinkProtocolV2(opt.sysid, 1, opt.key ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
let seq = 0;
let lastSignTicks = 0;
function send(msg) {
  let buffer = protocol.serialize(msg, seq++ & 255);
  if (opt.key) {
    // The signing clock in 10 us ticks, strictly increasing (node-mavlink's
    // own sign() takes milliseconds, too coarse for several frames a ms).
    const ticks = Math.max(lastSignTicks + 1, Math.floor((Date.now() - MavLinkProtocolV2.SIGNATURE_START_TIME) * 100));
    lastSignTicks = ticks;
    buffer = Buffer.concat([buffer, Buffer.alloc(MavLinkPacketSignature.SIGNATURE_LENGTH)]);
    const s = new MavLinkPacketSignature(buffer);
    s.linkId = 0;
    s.timestamp = ticks;
    s.signature = s.calculate(opt.key);
  }
  const to = state.peer || { port, address: '127.0.0.1' };
  socket.send(buffer, to.port, to.address);
}

function ack(command, result) {
  const a = new common.CommandAck();
  a.command = command; a.result = result; a.progress = 0; a.resultParam2 = 0;
  a.targetSystem = 0; a.targetComponent = 0;
  seen.acks[command] = (seen.acks[command] || []).concat([result]);
  send(a);
}

function heartbeat() {
  const hb = new minimal.Heartbeat();
  hb.type = 2; hb.autopilot = 12;
  hb.baseMode = 0x01 | (state.armed ? 0x80 : 0);  // custom mode enabled, armed bit
  hb.customMode = (state.mode << 16) | (state.sub << 24);
  hb.systemStatus = state.armed ? 4 : 3; hb.mavlinkVersion = 3;
  send(hb);
}

// A fixed attitude the test can check through our frames: heading 30 degrees
// (east of north), pitch 5 degrees nose up; body rates p, q, r = 0.1, 0.2, 0.3.
const yaw = opt.still ? 0 : 30 * Math.PI / 180, pitch = opt.still ? 0 : 5 * Math.PI / 180;
const RATES = opt.still ? [0, 0, 0] : [0.1, 0.2, 0.3];
const VEL = opt.still ? [0, 0, 0] : [0.5, 0.2, -0.1];
const Q = [Math.cos(yaw / 2) * Math.cos(pitch / 2), -Math.sin(yaw / 2) * Math.sin(pitch / 2),
  Math.cos(yaw / 2) * Math.sin(pitch / 2), Math.sin(yaw / 2) * Math.cos(pitch / 2)];  // qz(yaw) qy(pitch)
function attitude() {
  const a = new common.AttitudeQuaternion();
  a.timeBootMs = Number(bootNs() / 1000000n);
  [a.q1, a.q2, a.q3, a.q4] = Q;
  [a.rollspeed, a.pitchspeed, a.yawspeed] = RATES; a.reprOffsetQ = [0, 0, 0, 0];
  send(a);
}
function imu() {
  const m = new common.HighresImu();
  m.timeUsec = bootNs() / 1000n;
  m.xacc = 0; m.yacc = 0; m.zacc = -9.81; [m.xgyro, m.ygyro, m.zgyro] = RATES;
  m.xmag = 0; m.ymag = 0; m.zmag = 0; m.absPressure = 0; m.diffPressure = 0; m.pressureAlt = 0;
  m.temperature = 0; m.fieldsUpdated = 0; m.id = 0;
  send(m);
}
// PX4's velocity estimate in the body (FRD): 0.5 forward, 0.2 right, 0.1 up.
function odometry() {
  const o = new common.Odometry();
  o.timeUsec = bootNs() / 1000n; o.frameId = 1; o.childFrameId = 12; o.x = 0; o.y = 0; o.z = 0; o.q = Q;
  [o.vx, o.vy, o.vz] = VEL; [o.rollspeed, o.pitchspeed, o.yawspeed] = RATES;
  o.poseCovariance = new Array(21).fill(0); o.velocityCovariance = new Array(21).fill(0);
  o.resetCounter = 0; o.estimatorType = 0; o.quality = 100;
  send(o);
}
// --imu: the recording, and where the replay is.
let replay = null;
if (opt.imu) {
  const rows = (f) => fs.readFileSync(path.join(opt.imu, f), 'utf8').trim().split('\n').slice(1).map((l) => l.split(','));
  const first = BigInt(rows('images.csv')[0][0]);
  replay = { t0: null, boot0: 0n, next: 0, samples: rows('imu.csv').map((r) => ({
    t: BigInt(r[0]) - first, w: r.slice(1, 4).map(Number), rpy: r.slice(4, 7).map(Number), v: r.slice(7, 10).map(Number),
  })).filter((x) => x.t >= 0n) };
}
// Our q_OB (roll, pitch, yaw in the north-west-up level frame, FLU body) as PX4's q (NED, FRD): (w, x, -y, -z).
function px4Quaternion([r, p, y]) {
  const cr = Math.cos(r / 2), sr = Math.sin(r / 2), cp = Math.cos(p / 2), sp = Math.sin(p / 2);
  const cy = Math.cos(y / 2), sy = Math.sin(y / 2);
  const q = [cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr];
  return [q[0], q[1], -q[2], -q[3]];
}
function replayTick() {
  if (!replay || replay.t0 === null) return;
  const elapsed = process.hrtime.bigint() - replay.t0;
  while (replay.next < replay.samples.length && replay.samples[replay.next].t <= elapsed) {
    const x = replay.samples[replay.next++];
    const boot = replay.boot0 + x.t;
    const a = new common.AttitudeQuaternion();
    a.timeBootMs = Number(boot / 1000000n);
    [a.q1, a.q2, a.q3, a.q4] = px4Quaternion(x.rpy);
    [a.rollspeed, a.pitchspeed, a.yawspeed] = [x.w[0], -x.w[1], -x.w[2]];
    a.reprOffsetQ = [0, 0, 0, 0];
    send(a);
    const o = new common.Odometry();
    o.timeUsec = boot / 1000n; o.frameId = 1; o.childFrameId = 12; o.x = 0; o.y = 0; o.z = 0;
    o.q = px4Quaternion(x.rpy); [o.vx, o.vy, o.vz] = [x.v[0], -x.v[1], -x.v[2]];
    [o.rollspeed, o.pitchspeed, o.yawspeed] = [x.w[0], -x.w[1], -x.w[2]];
    o.poseCovariance = new Array(21).fill(0); o.velocityCovariance = new Array(21).fill(0);
    o.resetCounter = 0; o.estimatorType = 0; o.quality = 100;
    send(o);
  }
}
function extendedSysState() {
  const e = new common.ExtendedSysState();
  e.vtolState = 0; e.landedState = state.landed ? 1 : 2;  // MAV_LANDED_STATE_ON_GROUND / IN_AIR
  send(e);
}
const streams = replay ? { 245: extendedSysState } : { 31: attitude, 105: imu, 331: odometry, 245: extendedSysState };
const timers = {};
function setInterval_(id, us) {
  if (timers[id]) clearInterval(timers[id]);
  delete timers[id];
  if (us > 0 && streams[id]) timers[id] = setInterval(streams[id], Math.max(1, Math.round(us / 1000)));
}

// PX4's offboard rule: a setpoint stream above 2 Hz over the last second.
function streaming() {
  const t = nowS();
  state.setpointTimes = state.setpointTimes.filter((s) => t - s <= 1.0);
  return state.setpointTimes.length >= 3 && t - state.setpointTimes[state.setpointTimes.length - 1] < opt.lossTimeout;
}

const lastStamp = {};
function accepted(packet) {
  if (!opt.key) return true;
  if (!packet.signature || !packet.signature.matches(opt.key)) { seen.rejected_signature++; return false; }
  const stream = `${packet.header.sysid}/${packet.header.compid}/${packet.signature.linkId}`;
  const ts = packet.signature.timestamp;
  const nowTicks = (Date.now() - MavLinkProtocolV2.SIGNATURE_START_TIME) * 100;
  if ((lastStamp[stream] !== undefined && ts <= lastStamp[stream]) || ts < nowTicks - 6000000) {
    seen.replayed++;
    return false;
  }
  lastStamp[stream] = ts;
  return true;
}

function onPacket(packet) {
  if (!accepted(packet)) return;
  seen.frames++;
  // The companion's first frame (its answer to our heartbeat, which started
  // its camera replay): the IMU replay starts now.
  if (replay && replay.t0 === null) {
    replay.t0 = process.hrtime.bigint(); replay.boot0 = bootNs();
    setInterval(replayTick, 1);
  }
  const clazz = REGISTRY[packet.header.msgid];
  if (!clazz) return;
  const m = packet.protocol.data(packet.payload, clazz);
  switch (packet.header.msgid) {
    case 0:
      seen.heartbeats++; seen.companion_type = m.type;
      break;
    case 256:  // SETUP_SIGNING, as PX4 takes it: its key from now on (signed with the old one, if any: checked above)
      if (m.targetSystem === opt.sysid) {
        const key = Buffer.from(m.secretKey);
        if (!opt.key || !opt.key.equals(key)) seen.signing_setups++;
        opt.key = key;
        protocol = new MavLinkProtocolV2(opt.sysid, 1, MavLinkProtocolV2.IFLAG_SIGNED);
      }
      break;
    case 111:  // TIMESYNC: answer requests with the boot clock, ts1 echoed
      if (m.tc1 === 0n) {
        const r = new common.TimeSync();
        r.tc1 = bootNs(); r.ts1 = m.ts1; r.targetSystem = packet.header.sysid; r.targetComponent = packet.header.compid;
        seen.timesync_answered++;
        send(r);
      }
      break;
    case 82:  // SET_ATTITUDE_TARGET
      if (m.targetSystem !== opt.sysid && m.targetSystem !== 0) { seen.wrong_target++; break; }
      if (m.typeMask !== 7) seen.bad_type_mask++;
      seen.setpoints++;
      seen.last_q = m.q; seen.last_thrust = m.thrust;
      if (opt.record) recorded.push(`${m.q.join(',')},${m.thrust}`);
      state.setpointTimes.push(nowS());
      break;
    case 76: {  // COMMAND_LONG
      if (m.targetSystem !== opt.sysid && m.targetSystem !== 0) { seen.wrong_target++; break; }
      seen.commands[m.command] = (seen.commands[m.command] || 0) + 1;
      if (m.command === 400) {
        if (m._param1 === 1) {
          // Without a local position only OFFBOARD, on a running stream, may arm.
          if (!state.armed && !opt.position && !(state.mode === MAIN_OFFBOARD && streaming())) { seen.arm_denied++; ack(400, 2); }
          else { state.armed = true; state.landed = true; seen.armed_ever = true; ack(400, 0); }
        }
        // PX4 refuses a disarm unless forced or landed (Commander::disarm).
        else if (state.armed && m._param2 !== 21196 && !state.landed) { seen.disarm_denied++; ack(400, 2); }
        else { if (state.armed && !state.landed) seen.disarmed_in_air++; state.armed = false; state.landed = true; ack(400, 0); }
      } else if (m.command === 176) {
        if (m._param2 === MAIN_OFFBOARD) {
          if (streaming()) { state.mode = MAIN_OFFBOARD; state.sub = 0; seen.offboard_entered++; ack(176, 0); }
          else ack(176, 1);  // temporarily rejected: no setpoint stream yet
        } else { state.mode = m._param2; ack(176, 0); }
      } else if (m.command === 511) {
        seen.intervals[m._param1] = m._param2;
        setInterval_(m._param1, m._param2);
        ack(511, 0);
      } else ack(m.command, 3);
      heartbeat();  // PX4 publishes its new state right away
      break;
    }
  }
}

const input = new PassThrough();
input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser()).on('data', onPacket);
socket.on('message', (msg, rinfo) => { state.peer = { port: rinfo.port, address: rinfo.address }; input.write(msg); });
socket.bind(0, '127.0.0.1', () => {
  heartbeat();
  setInterval(heartbeat, 1000);
  timers[245] = setInterval(extendedSysState, 1000);
  // The land detector, every 10 ms.
  setInterval(() => {
    if (!state.armed) { state.landed = true; state.maybeLandedSince = null; return; }
    const low = state.mode === MAIN_AUTO || !(seen.last_thrust > 0.15);
    if (!low) { state.landed = false; state.maybeLandedSince = null; return; }
    if (state.maybeLandedSince === null) state.maybeLandedSince = nowS();
    if (!state.landed && nowS() - state.maybeLandedSince >= 1.0) state.landed = true;
  }, 10);
  // The offboard-loss failsafe (COM_OF_LOSS_T, then COM_OBL_RC_ACT: land).
  setInterval(() => {
    if (state.mode !== MAIN_OFFBOARD) return;
    const last = state.setpointTimes[state.setpointTimes.length - 1];
    if (last === undefined || nowS() - last > opt.lossTimeout) {
      state.mode = MAIN_AUTO; state.sub = SUB_AUTO_LAND; seen.offboard_lost++;
      heartbeat();
    }
  }, 10);
});

function finish() {
  if (opt.record) fs.writeFileSync(opt.record, 'qw,qx,qy,qz,thrust\n' + recorded.map((l) => l + '\n').join(''));
  console.log(JSON.stringify(seen, (k, v) => (typeof v === 'bigint' ? v.toString() : v)));
  process.exit(0);
}
process.on('SIGTERM', finish);
setTimeout(finish, opt.duration * 1000);
