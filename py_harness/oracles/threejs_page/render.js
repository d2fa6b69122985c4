// Renders a glTF file with three.js as footprint renders it: the default scene through the
// first camera met in a depth-first walk of its nodes (or footprint's framing camera), with the
// file's lights (or footprint's default light), tone mapping off, sRGB output, no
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

// A camera that frames the scene as `footprint render` does for a file without one: looking
// along −z at the centre of the world bounds, the bounding sphere (half the box's diagonal)
// filling a 45° view.
function framingCamera(root, width, height) {
  const box = new THREE.Box3().setFromObject(root, true);
  const lo = box.isEmpty() ? new THREE.Vector3(-1, -1, -1) : box.min;
  const hi = box.isEmpty() ? new THREE.Vector3(1, 1, 1) : box.max;
  const centre = lo.clone().add(hi).multiplyScalar(0.5);
  const r = Math.max(hi.clone().sub(lo).length() / 2, 1e-3);
  const dist = r / Math.sin(THREE.MathUtils.degToRad(22.5));
  const camera = new THREE.PerspectiveCamera(45, width / height, Math.max(dist - r, dist * 0.01), dist + r);
  camera.position.copy(centre).add(new THREE.Vector3(0, 0, dist));
  camera.lookAt(centre);
  return camera;
}

// footprint's light for a file without KHR_lights_punctual lights: a directional light along
// the view direction, intensity 1, and ambient light 0.2.
function defaultLights(scene, camera) {
  const light = new THREE.DirectionalLight(0xffffff, 1.0);
  camera.getWorldPosition(light.position);
  const forward = new THREE.Vector3();
  camera.getWorldDirection(forward);
  light.target.position.copy(light.position).add(forward);
  scene.add(light, light.target, new THREE.AmbientLight(0xffffff, 0.2));
}

window.renderGltf = async (url, width, height, background) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  // gltf.scene is a Group; a Scene holds the background
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  scene.updateMatrixWorld(true);
  const camera = firstCamera(gltf.scene) || framingCamera(gltf.scene, width, height);
  if (camera.isPerspectiveCamera && !cameraDef(gltf.parser, camera)?.perspective?.aspectRatio) {
    camera.aspect = width / height;  // glTF: without aspectRatio, the viewport's (GLTFLoader takes 1)
  }
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld(true);
  let lit = false;
  gltf.scene.traverse((o) => { lit = lit || o.isLight; });
  if (!lit) defaultLights(scene, camera);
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
