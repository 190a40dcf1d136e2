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

if (process.argv[3] === 'encode') {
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
