// Renders a glTF file with three.js as footprint renders it: the default scene through the
// first camera met in a depth-first walk of its nodes, tone mapping off, sRGB output, no
// antialiasing, one pixel per CSS pixel. window.renderGltf(url, width, height, background)
// resolves to the canvas's pixels as base64 RGBA, bottom row first (glReadPixels' order).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const canvas = document.getElementById('view');
// alpha off: the drawing buffer is opaque, as footprint's PNG over its background is;
// preserveDrawingBuffer: readPixels after the frame reads what was drawn.
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, alpha: false, preserveDrawingBuffer: true,
                                           powerPreference: 'high-performance' });
renderer.setPixelRatio(1);
renderer.toneMapping = THREE.NoToneMapping;
renderer.outputColorSpace = THREE.SRGBColorSpace;
const gl = renderer.getContext();
const debug = gl.getExtension('WEBGL_debug_renderer_info');
const aniso = gl.getExtension('EXT_texture_filter_anisotropic');

window.peerInfo = {
  three: THREE.REVISION,
  webgl: gl.getParameter(gl.VERSION),
  renderer: debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
  maxAnisotropy: aniso ? gl.getParameter(aniso.MAX_TEXTURE_MAX_ANISOTROPY_EXT) : 1,
};

function firstCamera(root) {
  // Object3D.traverse is depth first, parents before children, in the order of `children`,
  // which GLTFLoader keeps as the file's node order.
  let found = null;
  root.traverse((o) => { if (!found && o.isCamera) found = o; });
  return found;
}

function cameraDef(parser, camera) {
  // The camera's glTF definition, through the node it came from (a node with a camera and a
  // mesh is a group with the camera as a child).
  for (let o = camera; o; o = o.parent) {
    const node = parser.associations.get(o)?.nodes;
    if (node !== undefined && parser.json.nodes[node].camera !== undefined) return parser.json.cameras[parser.json.nodes[node].camera];
  }
  return null;
}

function dispose(root) {
  root.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    for (const m of [].concat(o.material || [])) {
      for (const v of Object.values(m)) if (v && v.isTexture) v.dispose();
      m.dispose();
    }
  });
}

function base64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

window.renderGltf = async (url, width, height, background) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  // gltf.scene is a Group; a Scene holds the background
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  const camera = firstCamera(gltf.scene);
  if (!camera) throw new Error(`${url}: no camera in the default scene`);
  if (camera.isPerspectiveCamera && !cameraDef(gltf.parser, camera)?.perspective?.aspectRatio) {
    camera.aspect = width / height;  // glTF: without aspectRatio, the viewport's (GLTFLoader takes 1)
  }
  camera.updateProjectionMatrix();
  // footprint's background is linear light; three.js writes the clear colour in the output's space
  scene.background = new THREE.Color().setRGB(background[0], background[1], background[2], THREE.LinearSRGBColorSpace);
  scene.updateMatrixWorld(true);
  renderer.setSize(width, height, false);
  renderer.render(scene, camera);
  const px = new Uint8Array(width * height * 4);
  gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const err = gl.getError();
  dispose(scene);
  renderer.renderLists.dispose();
  if (err !== gl.NO_ERROR) throw new Error(`${url}: WebGL error ${err}`);
  return base64(px);
};
window.peerReady = true;
