// The page side of tools/check-glb: loads model.glb with three.js's GLTFLoader, does what the
// configuration (the JSON in <script id="config">) asks, and ends by setting window.result to
// {info, view?, png?} or {error}. The conventions are in docs/design/threejs-check.md.
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';
import {DRACOLoader} from 'three/addons/loaders/DRACOLoader.js';
import {KTX2Loader} from 'three/addons/loaders/KTX2Loader.js';
import {MeshoptDecoder} from 'three/addons/libs/meshopt_decoder.module.js';

const DEFAULT_SHAPES = ['jawOpen', 'eyeBlinkLeft', 'mouthSmileLeft', 'mouthSmileRight',
                        'mouthOpen', 'smileLeft', 'smileRight'];
const FRAME_FOV_Y_DEG = 25;
const FRAME_MARGIN = 0.08;  // of the image, on each side

const config = JSON.parse(document.getElementById('config').textContent);
main(config).then((r) => { window.result = r; },
                  (e) => { window.result = {error: (e && e.message) ? e.message : String(e)}; });

async function main(cfg) {
  const renderer = new THREE.WebGLRenderer({antialias: cfg.mode === 'shot', preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  const draco = new DRACOLoader();
  draco.setDecoderPath('three/examples/jsm/libs/draco/gltf/');
  loader.setDRACOLoader(draco);
  const ktx2 = new KTX2Loader();
  ktx2.setTranscoderPath('three/examples/jsm/libs/basis/');
  ktx2.detectSupport(renderer);
  loader.setKTX2Loader(ktx2);
  const gltf = await loader.loadAsync('model.glb');
  gltf.scene.updateMatrixWorld(true);
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  if (!meshes.length) throw new Error('no mesh');
  const info = describe(meshes, cfg.shapes || []);
  if (cfg.mode === 'info') return {info};
  if (cfg.mode === 'shot') return {info, png: sideBySide(renderer, gltf, meshes, info.driven)};

  // 'frame' and 'render': the head framing is of the rest pose, before weights and yaw.
  let view = cfg.view;
  if (cfg.frame) view = frameHead(gltf, meshes, cfg.frameWidth, cfg.frameHeight);
  if (cfg.mode === 'frame') return {info, view};
  const rendered = {weights: setWeights(meshes, cfg.weights || {}), head_yaw_deg: cfg.headYawDeg || 0,
                    unlit: !!cfg.unlit};
  if (cfg.headYawDeg) rendered.head_node = yawHead(gltf, cfg.headYawDeg);
  if (cfg.unlit) makeUnlit(meshes);
  info.rendered = rendered;
  return {info, view, png: renderView(renderer, gltf, meshes, view, !cfg.unlit)};
}

function morphNames(mesh) {
  const dict = mesh.morphTargetDictionary || {};
  return Object.keys(dict).sort((a, b) => dict[a] - dict[b]);
}

// The first mesh's figures (what the clone test parses), then every mesh's.
function describe(meshes, wanted) {
  const first = meshes[0];
  const names = morphNames(first);
  const dict = first.morphTargetDictionary || {};
  return {
    vertices: first.geometry.attributes.position.count,
    morph_targets: names.length,
    textured: !!(first.material && first.material.map),
    driven: (wanted.length ? wanted : DEFAULT_SHAPES).filter((n) => n in dict),
    names,
    meshes: meshes.map((m) => {
      const n = morphNames(m);
      const vertices = m.geometry.attributes.position.count;
      return {name: m.name, vertices, morph_targets: n.length, names: n};
    }),
  };
}

// Sets each named morph target on every mesh that has it; the others keep the file's default weights.
function setWeights(meshes, weights) {
  const meshesSet = {};
  for (const [name, value] of Object.entries(weights)) {
    const hit = [];
    for (const m of meshes) {
      const dict = m.morphTargetDictionary;
      if (dict && name in dict) {
        m.morphTargetInfluences[dict[name]] = value;
        hit.push(m.name);
      }
    }
    if (!hit.length) throw new Error(`no mesh has a morph target named '${name}'`);
    meshesSet[name] = {value, meshes: hit};
  }
  return meshesSet;
}

// The scene object of a VRM humanoid bone (VRM 1.0, then VRM 0.x), else of the first glTF node (in file
// order) named `fallback` case-insensitively; null when there is none.
function findBone(gltf, human, fallback) {
  const json = gltf.parser.json;
  const ext = json.extensions || {};
  let index = -1;
  let source = '';
  const vrm1 = ext.VRMC_vrm && ext.VRMC_vrm.humanoid && ext.VRMC_vrm.humanoid.humanBones;
  const vrm0 = ext.VRM && ext.VRM.humanoid && ext.VRM.humanoid.humanBones;
  if (vrm1 && vrm1[human] && Number.isInteger(vrm1[human].node)) {
    index = vrm1[human].node;
    source = 'VRMC_vrm';
  } else if (Array.isArray(vrm0) && vrm0.some((b) => b.bone === human && Number.isInteger(b.node))) {
    index = vrm0.find((b) => b.bone === human && Number.isInteger(b.node)).node;
    source = 'VRM';
  } else {
    index = (json.nodes || []).findIndex((n) => (n.name || '').toLowerCase() === fallback.toLowerCase());
    source = 'name';
  }
  if (index < 0) return null;
  let object = null;
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (!object && a && a.nodes === index) object = o;
  });
  if (!object) return null;
  return {object, index, name: (json.nodes[index] && json.nodes[index].name) || `node ${index}`, source};
}

// Turns the head bone by `deg` about the world +Y axis through its world position, on top of its rest
// pose: local = inverse(parent world rotation) * R_y(deg) * rest world rotation.
function yawHead(gltf, deg) {
  const head = findBone(gltf, 'head', 'head');
  if (!head) throw new Error('--head-yaw: no head bone (no VRM humanoid head, no node named Head)');
  gltf.scene.updateMatrixWorld(true);
  const bone = head.object;
  const rest = bone.getWorldQuaternion(new THREE.Quaternion());
  const parent = new THREE.Quaternion();
  if (bone.parent) bone.parent.getWorldQuaternion(parent);
  const yaw = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 1, 0), deg * Math.PI / 180);
  bone.quaternion.copy(parent.invert().multiply(yaw).multiply(rest));
  gltf.scene.updateMatrixWorld(true);
  return head.name;
}

// Every material replaced by a MeshBasicMaterial with the same map, colour and alpha handling.
function makeUnlit(meshes) {
  const basic = (m) => new THREE.MeshBasicMaterial({
    map: m.map || null,
    color: m.color ? m.color.clone() : new THREE.Color(1, 1, 1),
    opacity: m.opacity,
    transparent: m.transparent,
    alphaTest: m.alphaTest,
    side: m.side,
    depthWrite: m.depthWrite,
    vertexColors: m.vertexColors,
  });
  for (const mesh of meshes)
    mesh.material = Array.isArray(mesh.material) ? mesh.material.map(basic) : basic(mesh.material);
}

function round6(x) { return Math.round(x * 1e6) / 1e6; }

// A view of the head: the box of the rest-pose vertices whose largest skin weight is on the head bone or
// one of its descendants (and of unskinned meshes under the head), seen from +Z through its centre, with
// a 25 degree vertical field of view and 8% of the image free on each side.
function frameHead(gltf, meshes, width, height) {
  const head = findBone(gltf, 'head', 'head');
  if (!head) throw new Error('--frame head: no head bone (no VRM humanoid head, no node named Head)');
  gltf.scene.updateMatrixWorld(true);
  const under = new Set();
  head.object.traverse((o) => under.add(o));
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  for (const mesh of meshes) {
    const count = mesh.geometry.attributes.position.count;
    if (mesh.isSkinnedMesh) {
      const joints = mesh.geometry.attributes.skinIndex;
      const weights = mesh.geometry.attributes.skinWeight;
      const bones = mesh.skeleton.bones;
      const w = new THREE.Vector4();
      const j = new THREE.Vector4();
      for (let i = 0; i < count; ++i) {
        w.fromBufferAttribute(weights, i);
        j.fromBufferAttribute(joints, i);
        let best = 0;
        for (let k = 1; k < 4; ++k)
          if (w.getComponent(k) > w.getComponent(best)) best = k;
        if (!under.has(bones[j.getComponent(best)])) continue;
        box.expandByPoint(mesh.getVertexPosition(i, v).applyMatrix4(mesh.matrixWorld));
      }
    } else if (under.has(mesh)) {
      for (let i = 0; i < count; ++i)
        box.expandByPoint(mesh.getVertexPosition(i, v).applyMatrix4(mesh.matrixWorld));
    }
  }
  if (box.isEmpty()) throw new Error(`--frame head: no vertex is skinned to the head bone '${head.name}'`);
  const centre = box.getCenter(new THREE.Vector3());
  const half = box.getSize(new THREE.Vector3()).multiplyScalar(0.5);
  const t = Math.tan(FRAME_FOV_Y_DEG * Math.PI / 360) * (1 - 2 * FRAME_MARGIN);
  // The box's front face is nearest to the camera, so it projects largest: fit it.
  const distance = half.z + Math.max(half.y / t, half.x / (t * width / height));
  const far = Math.max(100, 10 * (distance + half.length()));
  return {
    width, height, fov_y_deg: FRAME_FOV_Y_DEG,
    eye: [centre.x, centre.y, centre.z + distance].map(round6),
    target: [centre.x, centre.y, centre.z].map(round6),
    up: [0, 1, 0], near: 0.01, far: round6(far), background: [255, 255, 255],
  };
}

function srgb(rgb) {
  return new THREE.Color().setRGB(rgb[0] / 255, rgb[1] / 255, rgb[2] / 255, THREE.SRGBColorSpace);
}

function addLights(scene) {
  scene.add(new THREE.HemisphereLight(0xffffff, 0x555566, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(0.3, 0.5, 1);
  scene.add(sun);
}

// One frame of VIEW exactly: its pixel size, camera and background; no antialiasing.
function renderView(renderer, gltf, meshes, view, lit) {
  renderer.setSize(view.width, view.height, false);
  const scene = new THREE.Scene();
  scene.background = srgb(view.background);
  if (lit) addLights(scene);
  scene.add(gltf.scene);
  for (const m of meshes) m.frustumCulled = false;  // skinned bounds are of the rest pose
  const camera = new THREE.PerspectiveCamera(view.fov_y_deg, view.width / view.height, view.near, view.far);
  camera.position.fromArray(view.eye);
  camera.up.fromArray(view.up);
  camera.lookAt(new THREE.Vector3().fromArray(view.target));
  camera.updateMatrixWorld(true);
  renderer.render(scene, camera);
  return renderer.domElement.toDataURL('image/png');
}

// The legacy screenshot: neutral on the left, the driven shapes at weight 1 on the right, 640x360, lit,
// the whole scene framed.
function sideBySide(renderer, gltf, meshes, driven) {
  const W = 640, H = 360;
  renderer.setSize(W, H, false);
  renderer.setScissorTest(true);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  addLights(scene);
  scene.add(gltf.scene);
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  const camera = new THREE.PerspectiveCamera(25, (W / 2) / H, size.length() / 100, size.length() * 10);
  const dist = 1.1 * size.y / (2 * Math.tan(Math.PI * 25 / 360));
  camera.position.set(centre.x, centre.y, centre.z + size.z / 2 + dist);
  camera.lookAt(centre);
  const half = (x, names) => {
    for (const m of meshes) {
      if (!m.morphTargetInfluences) continue;
      m.morphTargetInfluences.fill(0);
      const dict = m.morphTargetDictionary || {};
      for (const n of names)
        if (n in dict) m.morphTargetInfluences[dict[n]] = 1;
    }
    renderer.setViewport(x, 0, W / 2, H);
    renderer.setScissor(x, 0, W / 2, H);
    renderer.render(scene, camera);
  };
  half(0, []);
  half(W / 2, driven);
  return renderer.domElement.toDataURL('image/png');
}
