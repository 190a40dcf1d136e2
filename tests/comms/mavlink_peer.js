// node-mavlink 2.3.0 as the independent MAVLink 2 implementation the codec is
// tested against (tests/comms/mavlink_frame_test.cc).
//   node mavlink_peer.js NODE_MODULES encode       one hex frame per line, the messages below
//   node mavlink_peer.js NODE_MODULES decode HEX..  one JSON object per frame it accepts
// Every field is set explicitly (node-mavlink defaults enum fields to strings).
const path = require('path');
const nm = require(path.resolve(process.argv[2], 'node-mavlink'));
const { MavLinkProtocolV2, MavLinkPacketSplitter, MavLinkPacketParser, minimal, common } = nm;
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };

function messages() {
  const hb = new minimal.Heartbeat();
  hb.type = 2; hb.autopilot = 12; hb.baseMode = 0x81; hb.customMode = 6 << 16; hb.systemStatus = 4;
  hb.mavlinkVersion = 3;
  const sat = new common.SetAttitudeTarget();
  sat.timeBootMs = 1234; sat.q = [0.5, 0.5, -0.5, 0.5]; sat.bodyRollRate = 0; sat.bodyPitchRate = 0;
  sat.bodyYawRate = 0; sat.thrust = 0.6; sat.targetSystem = 1; sat.targetComponent = 1; sat.typeMask = 7;
  sat.thrustBody = [0, 0, 0];
  const ts = new common.TimeSync();
  ts.tc1 = 0n; ts.ts1 = 1234567890123n; ts.targetSystem = 0; ts.targetComponent = 0;
  return [[hb, 1, 1, 5], [sat, 255, 190, 9], [ts, 255, 190, 10]];
}

// Every field non-zero where it can be, extensions included.
function moreMessages() {
  const aq = new common.AttitudeQuaternion();
  aq.timeBootMs = 4000000001; aq.q1 = 0.9; aq.q2 = -0.1; aq.q3 = 0.2; aq.q4 = -0.3;
  aq.rollspeed = 0.01; aq.pitchspeed = -0.02; aq.yawspeed = 0.5; aq.reprOffsetQ = [1, 0, 0, 0.25];
  const cl = new common.CommandLong();
  cl._param1 = 1; cl._param2 = 21196; cl._param3 = -3; cl._param4 = 4.5; cl._param5 = 5; cl._param6 = 6;
  cl._param7 = 7; cl.command = 400; cl.targetSystem = 1; cl.targetComponent = 1; cl.confirmation = 2;
  const ack = new common.CommandAck();
  ack.command = 176; ack.result = 4; ack.progress = 50; ack.resultParam2 = -123456; ack.targetSystem = 255;
  ack.targetComponent = 190;
  const imu = new common.HighresImu();
  imu.timeUsec = 123456789012345n; imu.xacc = 0.1; imu.yacc = -0.2; imu.zacc = -9.81; imu.xgyro = 0.01;
  imu.ygyro = -0.02; imu.zgyro = 0.03; imu.xmag = 0.2; imu.ymag = 0.1; imu.zmag = -0.4; imu.absPressure = 1013.25;
  imu.diffPressure = 0.5; imu.pressureAlt = 120.5; imu.temperature = 31.5; imu.fieldsUpdated = 0x1FFF; imu.id = 2;
  const od = new common.Odometry();
  od.timeUsec = 987654321098n; od.frameId = 1; od.childFrameId = 12; od.x = 1.5; od.y = -2.5; od.z = -0.75;
  od.q = [0.8, 0.1, -0.2, 0.3]; od.vx = 0.25; od.vy = -0.5; od.vz = 0.125; od.rollspeed = 0.01;
  od.pitchspeed = -0.02; od.yawspeed = 0.03; od.poseCovariance = Array.from({ length: 21 }, (_, k) => k + 1);
  od.velocityCovariance = Array.from({ length: 21 }, (_, k) => -(k + 1)); od.resetCounter = 7;
  od.estimatorType = 3; od.quality = -1;
  const ss = new common.SetupSigning();
  ss.targetSystem = 1; ss.targetComponent = 1; ss.initialTimestamp = 60466176000000n;
  ss.secretKey = Array.from({ length: 32 }, (_, k) => (k * 7 + 3) % 256);
  return [[aq, 1, 1, 11], [cl, 255, 190, 12], [ack, 1, 1, 13], [imu, 1, 1, 14], [od, 1, 1, 15], [ss, 255, 190, 16]];
}

if (process.argv[3] === 'signed') {
  // node-mavlink signing a HEARTBEAT with the key SHA-256("fpr test key"), link 3, at UNIX_MS.
  const { MavLinkPacketSignature } = nm;
  const key = MavLinkPacketSignature.key('fpr test key');
  const [msg, sysid, compid, seq] = messages()[0];
  const protocol = new MavLinkProtocolV2(sysid, compid, MavLinkProtocolV2.IFLAG_SIGNED);
  console.log(key.toString('hex'));
  console.log(protocol.sign(protocol.serialize(msg, seq), 3, key, Number(process.argv[4])).toString('hex'));
} else if (process.argv[3] === 'verify') {
  // Whether node-mavlink finds each frame's signature right for the key.
  const { MavLinkPacketSignature } = nm;
  const key = MavLinkPacketSignature.key('fpr test key');
  for (const hex of process.argv.slice(4)) {
    console.log(new MavLinkPacketSignature(Buffer.from(hex, 'hex')).matches(key) ? 'match' : 'mismatch');
  }
} else if (process.argv[3] === 'messages') {
  for (const [msg, sysid, compid, seq] of moreMessages()) {
    console.log(new MavLinkProtocolV2(sysid, compid).serialize(msg, seq).toString('hex'));
  }
} else if (process.argv[3] === 'encode') {
  for (const [msg, sysid, compid, seq] of messages()) {
    console.log(new MavLinkProtocolV2(sysid, compid).serialize(msg, seq).toString('hex'));
  }
} else if (process.argv[3] === 'decode') {
  const { PassThrough } = require('stream');
  const input = new PassThrough();
  const out = input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser());
  out.on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    console.log(JSON.stringify({ msgid: packet.header.msgid, seq: packet.header.seq, sysid: packet.header.sysid,
      compid: packet.header.compid, fields: data }, (k, v) => (typeof v === 'bigint' ? v.toString() : v)));
  });
  for (const hex of process.argv.slice(4)) input.write(Buffer.from(hex, 'hex'));
  input.end();
} else {
  console.error('usage: mavlink_peer.js NODE_MODULES encode|decode [HEX...]');
  process.exit(2);
}
