// kinetree view, the 3D layer: the model's shapes drawn with WebGL2, lit as
// `kinetree render` lights them (a sky/ground hemisphere, a key light from
// above the viewer's shoulder, a touch of specular; faces flat-shaded from
// screen-space derivatives), skinned meshes deformed on the GPU by linear
// blend with the joint matrices the server sends, a floor grid and axes.
// Matrices are row-major arrays of 16, uploaded transposed.
"use strict";

const MESH_VS = `#version 300 es
in vec3 a_pos;
#ifdef SKINNED
in vec4 a_joints;
in vec4 a_weights;
in vec2 a_uv;
uniform mat4 u_joints[MAX_JOINTS];
out vec2 v_uv;
#endif
uniform mat4 u_model;
uniform mat4 u_viewproj;
out vec3 v_world;
void main() {
#ifdef SKINNED
  mat4 skin = a_weights.x * u_joints[int(a_joints.x)] + a_weights.y * u_joints[int(a_joints.y)]
            + a_weights.z * u_joints[int(a_joints.z)] + a_weights.w * u_joints[int(a_joints.w)];
  vec4 world = skin * vec4(a_pos, 1.0);
  v_uv = a_uv;
#else
  vec4 world = u_model * vec4(a_pos, 1.0);
#endif
  v_world = world.xyz;
  gl_Position = u_viewproj * world;
}`;

const MESH_FS = `#version 300 es
precision highp float;
in vec3 v_world;
#ifdef SKINNED
in vec2 v_uv;
uniform sampler2D u_texture;
uniform bool u_textured;
#endif
uniform vec4 u_color;
uniform vec3 u_up;
uniform vec3 u_key;
uniform vec3 u_half;
uniform vec3 u_toward;
out vec4 color;
void main() {
  vec3 n = normalize(cross(dFdx(v_world), dFdy(v_world)));
  // Open meshes show their inside: light it as if it faced us.
  if (dot(n, u_toward) < 0.0) n = -n;
  float hemi = 0.5 * (1.0 + dot(n, u_up));
  float ambient = 0.22 + (0.50 - 0.22) * hemi;
  float diffuse = 0.62 * max(dot(n, u_key), 0.0);
  float spec = 0.18 * pow(max(dot(n, u_half), 0.0), 24.0);
  vec4 base = u_color;
#ifdef SKINNED
  if (u_textured) base *= texture(u_texture, v_uv);
#endif
  color = vec4(min(base.rgb * (ambient + diffuse) + spec, 1.0), base.a);
}`;

// Shadows: the shapes flattened onto the floor along the light, in a
// translucent grey (planar projected shadows: no self-shadowing).
const SHADOW_FS = `#version 300 es
precision highp float;
in vec3 v_world;
out vec4 color;
void main() { color = vec4(0.15, 0.16, 0.2, 0.22); }`;

// The picking pass: each shape in a colour that numbers it.
const PICK_FS = `#version 300 es
precision highp float;
in vec3 v_world;
uniform vec4 u_color;
out vec4 color;
void main() { color = u_color; }`;

const LINE_VS = `#version 300 es
in vec3 a_pos;
in vec3 a_color;
uniform mat4 u_viewproj;
out vec3 v_color;
void main() { v_color = a_color; gl_Position = u_viewproj * vec4(a_pos, 1.0); }`;

const LINE_FS = `#version 300 es
precision highp float;
in vec3 v_color;
out vec4 color;
void main() { color = vec4(v_color, 1.0); }`;

// The 4x4 product a·b of row-major arrays.
function mul4(a, b) {
  const m = new Array(16);
  for (let r = 0; r < 4; r++) {
    for (let c = 0; c < 4; c++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[4 * r + k] * b[4 * k + c];
      m[4 * r + c] = s;
    }
  }
  return m;
}

function compile(gl, vs, fs, defines) {
  const program = gl.createProgram();
  for (const [kind, text] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const shader = gl.createShader(kind);
    const source = text.replace("#version 300 es", "#version 300 es\n" + defines);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    gl.attachShader(program, shader);
  }
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
  const uniforms = {};
  const n = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < n; i++) {
    const name = gl.getActiveUniform(program, i).name.replace("[0]", "");
    uniforms[name] = gl.getUniformLocation(program, name);
  }
  return { program, uniforms, attribute: (name) => gl.getAttribLocation(program, name) };
}

// Whether WebGL runs in software (SwiftShader, llvmpipe): there MSAA costs
// several times the frame, so edges stay aliased and the frame rate usable.
function softwareWebGL() {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) return false;
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  gl.getExtension("WEBGL_lose_context")?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(String(name));
}

class Renderer {
  constructor(canvas) {
    const msaa = new URLSearchParams(location.search).get("msaa");
    this.software = softwareWebGL();
    this.msaa = msaa === "1" || (msaa !== "0" && !this.software);
    // Opaque, and not kept after it is shown: no blending, no copy per frame.
    // Who reads pixels (screenshots, tests) draws first, in the same task.
    const gl = canvas.getContext("webgl2", { antialias: this.msaa, alpha: false, stencil: true, preserveDrawingBuffer: false });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.canvas = canvas;
    // Enough joint matrices for a Mixamo character within the guaranteed uniforms.
    const vectors = gl.getParameter(gl.MAX_VERTEX_UNIFORM_VECTORS);
    this.maxJoints = Math.max(16, Math.min(256, Math.floor((vectors - 16) / 4)));
    this.rigid = compile(gl, MESH_VS, MESH_FS, "");
    this.skinned = compile(gl, MESH_VS, MESH_FS, `#define SKINNED\n#define MAX_JOINTS ${this.maxJoints}\n`);
    this.lines = compile(gl, LINE_VS, LINE_FS, "");
    this.picker = compile(gl, MESH_VS, PICK_FS, "");
    this.shadow = compile(gl, MESH_VS, SHADOW_FS, "");
    this.shadowSkinned = compile(gl, MESH_VS, SHADOW_FS, `#define SKINNED\n#define MAX_JOINTS ${this.maxJoints}\n`);
    this.layers = { visual: null, collision: null, skins: [] };
    this.grid = null;
    this.frames = 0;
  }

  // Geometries as the server sends them: counts, positions (f32), indices (u32).
  // A geometry's bytes (as /api/geometry sends them) into GPU buffers;
  // `closed`: its back faces may be culled.
  uploadGeometry(bytes, closed) {
    const gl = this.gl;
    const head = new Uint32Array(bytes, 0, 2);
    const [nv, nt] = [head[0], head[1]];
    const positions = new Float32Array(bytes, 8, 3 * nv);
    const indices = new Uint32Array(bytes, 8 + 12 * nv, 3 * nt);
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buffers = [
      this.buffer(gl.ARRAY_BUFFER, positions, this.rigid.attribute("a_pos"), 3),
      this.buffer(gl.ELEMENT_ARRAY_BUFFER, indices, -1, 0),
    ];
    gl.bindVertexArray(null);
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < positions.length; i++) {
      lo[i % 3] = Math.min(lo[i % 3], positions[i]);
      hi[i % 3] = Math.max(hi[i % 3], positions[i]);
    }
    return { vao, buffers, count: 3 * nt, lo, hi, closed: closed !== false };
  }

  // How many triangles the visual layer draws.
  triangles() {
    const layer = this.layers.visual;
    if (!layer) return 0;
    const rigid = layer.visuals.reduce((n, v) => n + (layer.geometries[v.geometry]?.count || 0) / 3, 0);
    return rigid + this.layers.skins.reduce((n, p) => n + p.count / 3, 0);
  }

  // The corners of every shape's box at the joint poses, in model space.
  corners(jointPoses) {
    const out = [];
    const layer = this.layers.visual;
    if (!layer || !jointPoses) return out;
    for (const v of layer.visuals) {
      const g = layer.geometries[v.geometry];
      const pose = jointPoses[v.joint];
      if (!g || !pose || !(g.lo[0] <= g.hi[0])) continue;
      const m = mul4(pose, v.placement);
      for (let k = 0; k < 8; k++) {
        const p = [0, 1, 2].map((a) => ((k >> a) & 1 ? g.hi[a] : g.lo[a]));
        out.push([0, 1, 2].map((r) => m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3]));
      }
    }
    return out;
  }

  // A skinned primitive: counts and whether it has texture coordinates,
  // positions, joints (as floats), weights, texture coordinates, indices.
  uploadSkin(bytes, info) {
    const gl = this.gl;
    const head = new Uint32Array(bytes, 0, 3);
    const [nv, nt, hasUv] = [head[0], head[1], head[2]];
    let at = 12;
    const floats = (n) => {
      const a = new Float32Array(bytes, at, n);
      at += 4 * n;
      return a;
    };
    const positions = floats(3 * nv);
    const joints = floats(4 * nv);
    const weights = floats(4 * nv);
    const uvs = hasUv ? floats(2 * nv) : null;
    const indices = new Uint32Array(bytes, at, 3 * nt);
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const p = this.skinned;
    const buffers = [
      this.buffer(gl.ARRAY_BUFFER, positions, p.attribute("a_pos"), 3),
      this.buffer(gl.ARRAY_BUFFER, joints, p.attribute("a_joints"), 4),
      this.buffer(gl.ARRAY_BUFFER, weights, p.attribute("a_weights"), 4),
      this.buffer(gl.ELEMENT_ARRAY_BUFFER, indices, -1, 0),
    ];
    if (uvs) buffers.push(this.buffer(gl.ARRAY_BUFFER, uvs, p.attribute("a_uv"), 2));
    gl.bindVertexArray(null);
    return { vao, buffers, count: 3 * nt, color: info.base_color, texture: null };
  }

  // A primitive's base colour texture from its image (decoded by the browser).
  async uploadTexture(prim, blob) {
    const gl = this.gl;
    const image = await createImageBitmap(blob);
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, image);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.REPEAT);
    prim.texture = texture;
  }

  // A buffer of `data` bound to `target` (an attribute of `size` floats at
  // `location`, when it is one); returned so that it can be freed.
  buffer(target, data, location, size) {
    const gl = this.gl;
    const buffer = gl.createBuffer();
    gl.bindBuffer(target, buffer);
    gl.bufferData(target, data, gl.STATIC_DRAW);
    if (location >= 0) {
      gl.enableVertexAttribArray(location);
      gl.vertexAttribPointer(location, size, gl.FLOAT, false, 0, 0);
    }
    return buffer;
  }

  // Frees what uploadGeometry or uploadSkin made for these (GPU memory is
  // not collected with the objects that name it).
  release(items) {
    const gl = this.gl;
    for (const item of items || []) {
      if (!item) continue;
      gl.deleteVertexArray(item.vao);
      for (const b of item.buffers || []) gl.deleteBuffer(b);
      if (item.texture) gl.deleteTexture(item.texture);
    }
  }

  // The floor grid at height `floor` along the model's up axis, and the world axes.
  setGrid(up, floor, size) {
    const gl = this.gl;
    this.floor = { up, height: floor };
    const step = Math.pow(10, Math.floor(Math.log10(Math.max(size, 1e-3) / 3)));
    const n = Math.ceil(size / step);
    const data = [];
    const at = (a, b) => (up === "y" ? [a, floor, b] : [a, b, floor]);
    const grey = [0.8, 0.81, 0.83];
    for (let k = -n; k <= n; k++) {
      data.push(...at(k * step, -n * step), ...grey, ...at(k * step, n * step), ...grey);
      data.push(...at(-n * step, k * step), ...grey, ...at(n * step, k * step), ...grey);
    }
    const axis = step;
    const colors = [[0.86, 0.12, 0.12], [0.12, 0.63, 0.12], [0.12, 0.24, 0.86]];
    for (let k = 0; k < 3; k++) {
      const e = [0, 0, 0];
      e[k] = axis;
      const o = [0, 0, 0];
      if (up === "y") o[1] = floor + 1e-4;
      else o[2] = floor + 1e-4;
      data.push(...o, ...colors[k], e[0] + o[0], e[1] + o[1], e[2] + o[2], ...colors[k]);
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(data), gl.STATIC_DRAW);
    const pos = this.lines.attribute("a_pos");
    const col = this.lines.attribute("a_color");
    gl.enableVertexAttribArray(pos);
    gl.vertexAttribPointer(pos, 3, gl.FLOAT, false, 24, 0);
    gl.enableVertexAttribArray(col);
    gl.vertexAttribPointer(col, 3, gl.FLOAT, false, 24, 12);
    gl.bindVertexArray(null);
    this.grid = { vao, count: data.length / 6 };
  }

  // Draws one frame. `scene`: view and proj (row-major), light directions
  // in model space, joint poses, which layers, skin matrices, the grid.
  draw(scene) {
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0.96, 0.97, 0.98, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    // One product per frame, not per vertex.
    const viewproj = mul4(scene.proj, scene.view);
    if (scene.grid && this.grid) {
      const p = this.lines;
      gl.useProgram(p.program);
      gl.uniformMatrix4fv(p.uniforms.u_viewproj, true, viewproj);
      gl.bindVertexArray(this.grid.vao);
      gl.drawArrays(gl.LINES, 0, this.grid.count);
    }
    const light = (p) => {
      gl.useProgram(p.program);
      gl.uniformMatrix4fv(p.uniforms.u_viewproj, true, viewproj);
      gl.uniform3fv(p.uniforms.u_up, scene.up);
      gl.uniform3fv(p.uniforms.u_key, scene.key);
      gl.uniform3fv(p.uniforms.u_half, scene.half);
      gl.uniform3fv(p.uniforms.u_toward, scene.toward);
    };
    if (scene.shadows && this.floor) this.drawShadows(scene, viewproj);
    // Closed meshes face outward: their back faces are hidden anyway, and
    // skipping them halves the raster work. Open ones (the server says
    // which) are drawn from both sides, as `kinetree render` draws them.
    gl.cullFace(gl.BACK);
    // Seen from outside, outward faces wind counter-clockwise on screen.
    gl.frontFace(gl.CCW);
    for (const name of ["visual", "collision"]) {
      const layer = this.layers[name];
      if (!layer || !scene.layers[name] || !scene.jointPoses) continue;
      light(this.rigid);
      for (const v of layer.visuals) {
        const g = layer.geometries[v.geometry];
        const pose = scene.jointPoses[v.joint];
        if (!g || !pose) continue;
        gl.uniformMatrix4fv(this.rigid.uniforms.u_model, true, mul4(pose, v.placement));
        gl.uniform4fv(this.rigid.uniforms.u_color, v.color);
        if (g.closed) gl.enable(gl.CULL_FACE);
        else gl.disable(gl.CULL_FACE);
        gl.bindVertexArray(g.vao);
        gl.drawElements(gl.TRIANGLES, g.count, gl.UNSIGNED_INT, 0);
      }
    }
    if (scene.layers.visual && scene.skin && this.layers.skins.length) {
      // glTF materials are single-sided unless they say otherwise.
      gl.enable(gl.CULL_FACE);
      light(this.skinned);
      this.layers.skins.forEach((prim, k) => {
        const joints = scene.skin[k];
        if (!joints || joints.length / 16 > this.maxJoints) return;
        const u = this.skinned.uniforms;
        // An untextured white material would read as plaster: a skin tone instead.
        const plain = !prim.texture && prim.color.every((c) => c === 1);
        gl.uniform4fv(u.u_color, plain ? [0.85, 0.62, 0.42, 1] : prim.color);
        gl.uniform1i(u.u_textured, prim.texture ? 1 : 0);
        if (prim.texture) {
          gl.activeTexture(gl.TEXTURE0);
          gl.bindTexture(gl.TEXTURE_2D, prim.texture);
          gl.uniform1i(u.u_texture, 0);
        }
        gl.uniformMatrix4fv(u.u_joints, true, new Float32Array(joints));
        gl.bindVertexArray(prim.vao);
        gl.drawElements(gl.TRIANGLES, prim.count, gl.UNSIGNED_INT, 0);
      });
    }
    gl.bindVertexArray(null);
    this.frames++;
  }
}

// The visual under canvas pixel (x, y) (top-left origin), or null: the
// shapes drawn once more off screen, each in the colour of its index.
Renderer.prototype.pick = function (scene, x, y) {
  const gl = this.gl;
  const layer = this.layers.visual;
  if (!layer || !scene.jointPoses) return null;
  const [w, h] = [this.canvas.width, this.canvas.height];
  const fb = gl.createFramebuffer();
  const colour = gl.createRenderbuffer();
  const depth = gl.createRenderbuffer();
  gl.bindRenderbuffer(gl.RENDERBUFFER, colour);
  gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, w, h);
  gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
  gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
  gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
  gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, colour);
  gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
  gl.viewport(0, 0, w, h);
  gl.clearColor(0, 0, 0, 0);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  gl.disable(gl.CULL_FACE);
  const p = this.picker;
  gl.useProgram(p.program);
  gl.uniformMatrix4fv(p.uniforms.u_viewproj, true, mul4(scene.proj, scene.view));
  layer.visuals.forEach((v, k) => {
    const g = layer.geometries[v.geometry];
    const pose = scene.jointPoses[v.joint];
    if (!g || !pose) return;
    const id = k + 1;
    gl.uniformMatrix4fv(p.uniforms.u_model, true, mul4(pose, v.placement));
    gl.uniform4fv(p.uniforms.u_color, [(id & 255) / 255, ((id >> 8) & 255) / 255, ((id >> 16) & 255) / 255, 1]);
    gl.bindVertexArray(g.vao);
    gl.drawElements(gl.TRIANGLES, g.count, gl.UNSIGNED_INT, 0);
  });
  gl.bindVertexArray(null);
  const px = new Uint8Array(4);
  gl.readPixels(Math.round(x), h - 1 - Math.round(y), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.deleteFramebuffer(fb);
  gl.deleteRenderbuffer(colour);
  gl.deleteRenderbuffer(depth);
  const id = px[0] | (px[1] << 8) | (px[2] << 16);
  return id > 0 ? layer.visuals[id - 1] : null;
};

// The projection onto the floor plane (normal n, height h) along the light
// direction l, as a row-major matrix: p ↦ p − l (n·p − h) / (n·l).
function flatten(n, h, l) {
  const d = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
  const m = [];
  for (let r = 0; r < 3; r++) {
    const row = [0, 1, 2].map((c) => (r === c ? 1 : 0) - (l[r] * n[c]) / d);
    row.push((l[r] * h) / d);
    m.push(...row);
  }
  m.push(0, 0, 0, 1);
  return m;
}

Renderer.prototype.drawShadows = function (scene, viewproj) {
  const gl = this.gl;
  const n = this.floor.up === "y" ? [0, 1, 0] : [0, 0, 1];
  // The light from straight above, leaning with the key light.
  const l = scene.key.map((x, k) => x * 0.5 + n[k]);
  // A hair above the floor, so that the grid does not show through.
  const h = this.floor.height + 1e-3;
  const flat = mul4(viewproj, flatten(n, h, l));
  gl.enable(gl.BLEND);
  gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
  // Each pixel darkened once, however many shapes overlap there.
  gl.enable(gl.STENCIL_TEST);
  gl.clearStencil(0);
  gl.clear(gl.STENCIL_BUFFER_BIT);
  gl.stencilFunc(gl.EQUAL, 0, 0xff);
  gl.stencilOp(gl.KEEP, gl.KEEP, gl.INCR);
  gl.depthMask(false);
  gl.disable(gl.CULL_FACE);
  const layer = this.layers.visual;
  if (layer && scene.layers.visual && scene.jointPoses) {
    const p = this.shadow;
    gl.useProgram(p.program);
    gl.uniformMatrix4fv(p.uniforms.u_viewproj, true, flat);
    for (const v of layer.visuals) {
      const g = layer.geometries[v.geometry];
      const pose = scene.jointPoses[v.joint];
      if (!g || !pose) continue;
      gl.uniformMatrix4fv(p.uniforms.u_model, true, mul4(pose, v.placement));
      gl.bindVertexArray(g.vao);
      gl.drawElements(gl.TRIANGLES, g.count, gl.UNSIGNED_INT, 0);
    }
  }
  if (scene.layers.visual && scene.skin && this.layers.skins.length) {
    const p = this.shadowSkinned;
    gl.useProgram(p.program);
    gl.uniformMatrix4fv(p.uniforms.u_viewproj, true, flat);
    this.layers.skins.forEach((prim, k) => {
      const joints = scene.skin[k];
      if (!joints || joints.length / 16 > this.maxJoints) return;
      gl.uniformMatrix4fv(p.uniforms.u_joints, true, new Float32Array(joints));
      gl.bindVertexArray(prim.vao);
      gl.drawElements(gl.TRIANGLES, prim.count, gl.UNSIGNED_INT, 0);
    });
  }
  gl.bindVertexArray(null);
  gl.depthMask(true);
  gl.disable(gl.STENCIL_TEST);
  gl.disable(gl.BLEND);
};

window.KinetreeRenderer = Renderer;
