#!/usr/bin/env node
// Runs js-aruco2's own detector (an independent ArUco implementation) on binary
// PGM images and prints, as JSON, the ids and corners it finds in each.
// Usage: node js_aruco2_detect.js JS_ARUCO2_DIR DICTIONARY IMAGE.pgm...
'use strict';
const fs = require('fs');
const path = require('path');

const [jsDir, dictionaryName, ...files] = process.argv.slice(2);
const { AR } = require(path.resolve(jsDir, 'src', 'aruco.js'));

function readPgm(file) {
  const buf = fs.readFileSync(file);
  // Header: "P5", width, height, maxval, each followed by whitespace.
  const fields = [];
  let pos = 0;
  while (fields.length < 4) {
    while (/\s/.test(String.fromCharCode(buf[pos]))) pos++;
    let start = pos;
    while (!/\s/.test(String.fromCharCode(buf[pos]))) pos++;
    fields.push(buf.toString('latin1', start, pos));
  }
  pos++;
  const [magic, w, h, maxval] = fields;
  if (magic !== 'P5' || maxval !== '255') throw new Error(`${file}: not an 8-bit binary PGM`);
  const width = Number(w), height = Number(h);
  const rgba = new Uint8ClampedArray(width * height * 4);
  for (let i = 0; i < width * height; i++) {
    const g = buf[pos + i];
    rgba[4 * i] = g; rgba[4 * i + 1] = g; rgba[4 * i + 2] = g; rgba[4 * i + 3] = 255;
  }
  return { width, height, data: rgba };
}

const detector = new AR.Detector({ dictionaryName });
const out = files.map((file) => {
  const img = readPgm(file);
  const markers = detector.detect(img).map((m) => ({
    id: m.id,
    distance: m.hammingDistance,
    corners: m.corners.map((c) => [c.x, c.y]),
  }));
  return { file, markers };
});
process.stdout.write(JSON.stringify(out) + '\n');
