// Decodes a binary point block of a fungraph-view file (docs/cli/view.md, "Encoding"):
// base64 of count x 3 uint16 little-endian positions, quantised over the block's box
// (p = box_min + q / 65535 * (box_max - box_min)), followed, when has_colors, by count x 3 uint8
// sRGB colours.
export function base64Bytes(text) {
  const binary = atob(text.replace(/\s+/g, ''));
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

export function decodeBlock(block) {
  const el = document.getElementById(block.block_id);
  if (!el) throw new Error(`missing point block <script id="${block.block_id}">`);
  const bytes = base64Bytes(el.textContent);
  const n = block.count;
  const expected = n * 6 + (block.has_colors ? n * 3 : 0);
  if (bytes.length !== expected) {
    throw new Error(`point block ${block.block_id}: ${bytes.length} bytes, expected ${expected}`);
  }
  const view = new DataView(bytes.buffer);
  const positions = new Float32Array(n * 3);
  const min = block.box_min;
  const scale = [0, 1, 2].map((k) => (block.box_max[k] - min[k]) / 65535);
  for (let i = 0, at = 0; i < 3 * n; ++i, at += 2) {
    const k = i % 3;
    positions[i] = min[k] + view.getUint16(at, true) * scale[k];
  }
  const colors = block.has_colors ? bytes.subarray(n * 6, n * 9) : null;
  return {positions, colors};
}
