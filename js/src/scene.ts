// The three.js scene: renderer, orbit camera, lights, and the meshes the view draws (the
// surface with per-face colours, the placements' shadows, the suggestion shown, the drag
// shadow, the cursor dot and the built solid). Renders on demand.

import {
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  HemisphereLight,
  Line,
  LineBasicMaterial,
  Mesh,
  MeshBasicMaterial,
  MeshStandardMaterial,
  PerspectiveCamera,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { computeBoundsTree, disposeBoundsTree } from "three-mesh-bvh";
import type { TriangleArrays } from "./buffers";
import { frameSphere, VIEW_DIRECTION } from "./framing";
import { type Bounds, boundingSphere, SELECTED_MATERIAL, SHADOW_MATERIAL } from "./geometry";
import { Picker } from "./picking";
import type { BentShadow } from "./shadows";

// three-mesh-bvh's documented extension of BufferGeometry. three.js is bundled into this
// module, so this touches only the view's own copy of it.
BufferGeometry.prototype.computeBoundsTree = computeBoundsTree;
BufferGeometry.prototype.disposeBoundsTree = disposeBoundsTree;

const FOV = 35;
export const COLORS = {
  surface: 0xc9ced6,
  shadow: 0x2b7bd6,
  selected: 0xf08c00,
  suggestion: 0x2bb673,
  preview: 0xf08c00,
  region: 0xa6cff2,
  hover: 0xdcedfc,
  hoverRegion: 0xc4e1f8,
  drop: 0xffd08a,
  cursor: 0xe03a3e,
  solid: 0xb7bcc6,
  sky: 0xffffff,
  ground: 0x5a5f66,
} as const;

function overlay(color: number, offset: number, extra: object = {}): MeshStandardMaterial {
  return new MeshStandardMaterial({
    color,
    roughness: 0.5,
    polygonOffset: true,
    polygonOffsetFactor: -offset,
    polygonOffsetUnits: -offset,
    ...extra,
  });
}

function indexed(mesh: TriangleArrays | BentShadow): BufferGeometry {
  const g = new BufferGeometry();
  g.setAttribute("position", new BufferAttribute(mesh.positions, 3));
  g.setIndex(new BufferAttribute(mesh.indices, 1));
  g.computeVertexNormals();
  return g;
}

export class Scene3D {
  readonly scene = new Scene();
  readonly camera = new PerspectiveCamera(FOV, 1, 0.1, 1000);
  readonly surface: Mesh<BufferGeometry, MeshStandardMaterial>;
  readonly picker: Picker;
  renderer: WebGLRenderer | null = null;
  controls: OrbitControls | null = null;
  bounds: Bounds | null = null;
  triangles = 0;
  colors: BufferAttribute | null = null;
  /** Called before every frame is drawn (e.g. to move the cursor dot and the handles). */
  beforeDraw: () => void = () => {};
  /** Called after a frame is drawn. */
  afterDraw: () => void = () => {};
  /** Called when the browser takes the WebGL context away (true) or gives it back. */
  onContextLost: (lost: boolean) => void = () => {};

  private readonly shadows: Mesh<BufferGeometry, MeshStandardMaterial[]>;
  private readonly suggestion: Mesh<BufferGeometry, MeshStandardMaterial>;
  private readonly preview: Mesh<BufferGeometry, MeshStandardMaterial>;
  private readonly solid: Mesh<BufferGeometry, MeshStandardMaterial>;
  private readonly stroke: Line<BufferGeometry, LineBasicMaterial>;
  readonly cursor: Mesh<SphereGeometry, MeshBasicMaterial>;
  private frame = 0;
  private needsFraming = false;
  private disposed = false;

  constructor(private readonly stage: HTMLElement) {
    this.surface = new Mesh(
      new BufferGeometry(),
      // White times the per-face colour attribute (the region, the hovered candidate).
      new MeshStandardMaterial({
        color: 0xffffff,
        vertexColors: true,
        roughness: 0.65,
        metalness: 0.05,
      }),
    );
    this.picker = new Picker(this.surface, this.camera);
    const shadowMaterials: MeshStandardMaterial[] = [];
    shadowMaterials[SHADOW_MATERIAL] = overlay(COLORS.shadow, 2);
    shadowMaterials[SELECTED_MATERIAL] = overlay(COLORS.selected, 3, {
      emissive: new Color(COLORS.selected).multiplyScalar(0.35),
    });
    this.shadows = new Mesh(new BufferGeometry(), shadowMaterials);
    this.shadows.renderOrder = 1;
    // The suggestion shown: translucent, and a colour of its own, over the placed shadows.
    this.suggestion = new Mesh(
      new BufferGeometry(),
      overlay(COLORS.suggestion, 4, {
        emissive: new Color(COLORS.suggestion).multiplyScalar(0.25),
        transparent: true,
        opacity: 0.55,
        depthWrite: false,
      }),
    );
    this.suggestion.renderOrder = 2;
    this.preview = new Mesh(
      new BufferGeometry(),
      overlay(COLORS.preview, 6, {
        emissive: new Color(COLORS.preview).multiplyScalar(0.4),
        transparent: true,
        opacity: 0.8,
        depthWrite: false,
      }),
    );
    this.preview.renderOrder = 4;
    this.preview.visible = false;
    this.solid = new Mesh(
      new BufferGeometry(),
      new MeshStandardMaterial({ color: COLORS.solid, roughness: 0.55, metalness: 0.05 }),
    );
    this.solid.visible = false;
    // A line being drawn (the Line tool), over everything.
    this.stroke = new Line(
      new BufferGeometry(),
      new LineBasicMaterial({ color: COLORS.selected, depthTest: false }),
    );
    this.stroke.renderOrder = 5;
    this.stroke.visible = false;
    this.cursor = new Mesh(
      new SphereGeometry(1, 16, 12),
      new MeshBasicMaterial({ color: COLORS.cursor }),
    );
    this.cursor.visible = false;
    this.cursor.renderOrder = 3;

    this.camera.up.set(0, 0, 1);
    // Lights ride with the camera (key from the upper left, fill from the right), so every
    // side of the part reads well whichever way it is turned; the sky light is world z-up.
    const key = new DirectionalLight(0xffffff, 2.2);
    key.position.set(-1, 1.2, 1);
    const fill = new DirectionalLight(0xffffff, 0.6);
    fill.position.set(1.2, -0.3, 0.6);
    for (const light of [key, fill]) {
      light.target.position.set(0, 0, -1);
      this.camera.add(light, light.target);
    }
    const sky = new HemisphereLight(COLORS.sky, COLORS.ground, 1.0);
    sky.position.set(0, 0, 1);
    this.scene.add(
      sky,
      this.camera,
      this.surface,
      this.shadows,
      this.suggestion,
      this.preview,
      this.solid,
      this.stroke,
      this.cursor,
    );
  }

  /** Creates the WebGL renderer; returns an error message if WebGL is not available. */
  start(signal: AbortSignal): string | null {
    let renderer: WebGLRenderer;
    try {
      // preserveDrawingBuffer: the view renders on demand, so the last frame must stay on
      // the canvas (for "save image", screenshots and tests reading pixels).
      renderer = new WebGLRenderer({ antialias: true, alpha: true, preserveDrawingBuffer: true });
    } catch (err) {
      return `WebGL is not available here, so the 3D view cannot be drawn (${String(err)})`;
    }
    this.renderer = renderer;
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setClearColor(0x000000, 0);
    const canvas = renderer.domElement;
    canvas.setAttribute("data-testid", "tabby-canvas");
    canvas.tabIndex = -1;
    this.stage.append(canvas);
    const controls = new OrbitControls(this.camera, canvas);
    controls.enableDamping = true;
    controls.dampingFactor = 0.12;
    controls.addEventListener("change", () => this.requestRender());
    this.controls = controls;
    canvas.addEventListener(
      "webglcontextlost",
      (e) => {
        e.preventDefault(); // lets the browser restore it
        this.onContextLost(true);
      },
      { signal },
    );
    canvas.addEventListener(
      "webglcontextrestored",
      () => {
        this.onContextLost(false);
        this.requestRender();
      },
      { signal },
    );
    const observer = new ResizeObserver(() => this.requestRender());
    observer.observe(this.stage);
    signal.addEventListener("abort", () => observer.disconnect());
    return null;
  }

  get canvas(): HTMLCanvasElement | null {
    return this.renderer?.domElement ?? null;
  }

  /**
   * The surface, shaded with creased normals (three.js `toCreasedNormals`: smooth under
   * `creaseDeg`, sharp edges stay sharp). The geometry is non-indexed in face order, so
   * triangle `t` drawn is face `t` of the kernel's mesh.
   */
  setSurface(shaded: BufferGeometry, positions: Float32Array): void {
    const old = this.surface.geometry;
    old.disposeBoundsTree();
    old.dispose();
    this.surface.geometry = shaded;
    this.triangles = shaded.attributes.position ? shaded.attributes.position.count / 3 : 0;
    this.colors = new BufferAttribute(new Float32Array(this.triangles * 9), 3);
    shaded.setAttribute("color", this.colors);
    if (this.triangles > 0) shaded.computeBoundsTree();
    this.bounds = boundingSphere(positions);
    this.cursor.scale.setScalar(this.bounds.radius * 0.012);
    this.cursor.visible = false;
    // Framed at the next frame that has a real size: a view is often created before it is
    // attached to the page (zero width), and framing then would use a wrong aspect.
    this.needsFraming = true;
  }

  setShadows(
    mesh: TriangleArrays | null,
    groups: readonly { start: number; count: number; materialIndex: number }[],
  ): void {
    this.shadows.geometry.dispose();
    const g = mesh ? indexed(mesh) : new BufferGeometry();
    for (const group of groups) g.addGroup(group.start, group.count, group.materialIndex);
    this.shadows.geometry = g;
  }

  setSuggestion(mesh: TriangleArrays | null): void {
    this.suggestion.geometry.dispose();
    this.suggestion.geometry = mesh ? indexed(mesh) : new BufferGeometry();
  }

  /** The browser-bent drag shadow (null hides it). */
  setPreview(bent: BentShadow | null): void {
    this.preview.geometry.dispose();
    this.preview.geometry = bent ? indexed(bent) : new BufferGeometry();
    this.preview.visible = bent !== null;
    this.requestRender();
  }

  /** The line being drawn (null hides it). */
  setStroke(points: readonly (readonly [number, number, number])[] | null): void {
    this.stroke.geometry.dispose();
    const g = new BufferGeometry();
    if (points && points.length > 1) {
      g.setAttribute("position", new BufferAttribute(new Float32Array(points.flat()), 3));
    }
    this.stroke.geometry = g;
    this.stroke.visible = points !== null && points.length > 1;
    this.requestRender();
  }

  get previewFaces(): number {
    const index = this.preview.geometry.index;
    return this.preview.visible && index ? index.count / 3 : 0;
  }

  /** The built solid (null: none), drawn instead of the design while `showSolid` is on. */
  setSolid(mesh: TriangleArrays | null): void {
    this.solid.geometry.dispose();
    this.solid.geometry = mesh ? indexed(mesh) : new BufferGeometry();
  }

  get solidShown(): boolean {
    return this.solid.visible;
  }

  showSolid(on: boolean): void {
    this.solid.visible = on;
    for (const m of [this.surface, this.shadows, this.suggestion]) m.visible = !on;
    this.requestRender();
  }

  /** Client coordinates of a world point, or null when it is behind the camera. */
  project(p: readonly [number, number, number]): [number, number] | null {
    const canvas = this.canvas;
    if (!canvas) return null;
    const v = new Vector3(p[0], p[1], p[2]).project(this.camera);
    if (v.z > 1) return null;
    const r = canvas.getBoundingClientRect();
    return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
  }

  requestRender(): void {
    if (this.frame !== 0 || this.disposed) return;
    this.frame = requestAnimationFrame(() => {
      this.frame = 0;
      this.draw();
    });
  }

  private draw(): void {
    const renderer = this.renderer;
    if (!renderer || this.disposed) return;
    // Not laid out yet (created before being attached, or in a hidden tab): the
    // ResizeObserver asks for a frame again once the stage has a size.
    if (!this.fitToStage(renderer)) return;
    if (this.needsFraming) {
      this.needsFraming = false;
      this.frameCamera();
    }
    this.beforeDraw();
    // With damping, update() keeps emitting "change" (and so new frames) until it settles.
    this.controls?.update();
    renderer.render(this.scene, this.camera);
    this.afterDraw();
  }

  private fitToStage(renderer: WebGLRenderer): boolean {
    const width = Math.floor(this.stage.clientWidth);
    const height = Math.floor(this.stage.clientHeight);
    if (width <= 0 || height <= 0) return false;
    const canvas = renderer.domElement;
    if (canvas.clientWidth !== width || canvas.clientHeight !== height) {
      renderer.setSize(width, height, true);
      this.camera.aspect = width / height;
      this.camera.updateProjectionMatrix();
    }
    return true;
  }

  private frameCamera(): void {
    if (!this.bounds) return;
    const { center, radius } = this.bounds;
    const f = frameSphere(radius, FOV, this.camera.aspect);
    const c = new Vector3(center[0], center[1], center[2]);
    const dir = new Vector3(VIEW_DIRECTION[0], VIEW_DIRECTION[1], VIEW_DIRECTION[2]);
    this.camera.position.copy(c).addScaledVector(dir, f.distance);
    this.camera.near = f.near;
    this.camera.far = f.far;
    this.camera.updateProjectionMatrix();
    if (this.controls) {
      this.controls.target.copy(c);
      this.controls.minDistance = f.minDistance;
      this.controls.maxDistance = f.maxDistance;
      this.controls.update();
    }
  }

  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    if (this.frame !== 0) cancelAnimationFrame(this.frame);
    this.controls?.dispose();
    this.surface.geometry.disposeBoundsTree();
    this.stroke.geometry.dispose();
    this.stroke.material.dispose();
    for (const m of [this.surface, this.suggestion, this.preview, this.solid, this.cursor]) {
      m.geometry.dispose();
      m.material.dispose();
    }
    this.shadows.geometry.dispose();
    for (const m of this.shadows.material) m.dispose();
    if (this.renderer) {
      this.renderer.dispose();
      this.renderer.forceContextLoss();
      this.renderer.domElement.remove();
    }
  }
}
