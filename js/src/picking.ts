// Picking on the surface with three-mesh-bvh: the ray under the cursor (hover, clicks,
// drops) and the nearest surface point (snapping a drag shadow's vertices).

import {
  type BufferGeometry,
  type Material,
  type Mesh,
  type PerspectiveCamera,
  Raycaster,
  Vector2,
  Vector3,
} from "three";
import { acceleratedRaycast, type HitPointInfo, type MeshBVH } from "three-mesh-bvh";
import { triangleOfVertex } from "./geometry";
import { toNdc } from "./pointer";
import type { Closest, Vec3 } from "./shadows";

export interface Hit {
  readonly point: Vec3;
  /** The kernel's face index. */
  readonly face: number;
  /** The face's unit normal. */
  readonly normal: Vec3;
}

export class Picker {
  private readonly raycaster = new Raycaster();
  private readonly ndc = new Vector2();
  private readonly query = new Vector3();
  private readonly info: HitPointInfo = { point: new Vector3(), distance: 0, faceIndex: 0 };

  constructor(
    private readonly mesh: Mesh<BufferGeometry, Material>,
    private readonly camera: PerspectiveCamera,
  ) {
    this.mesh.raycast = acceleratedRaycast;
    this.raycaster.firstHitOnly = true;
  }

  /** The surface point under a client-space position, or null. */
  hitAt(clientX: number, clientY: number, canvas: HTMLCanvasElement | null): Hit | null {
    if (!canvas || !this.mesh.geometry.boundsTree || !this.mesh.visible) return null;
    const [x, y] = toNdc(clientX, clientY, canvas.getBoundingClientRect());
    this.ndc.set(x, y);
    this.raycaster.setFromCamera(this.ndc, this.camera);
    const hit = this.raycaster.intersectObject(this.mesh, false)[0];
    if (!hit?.face) return null;
    const p = hit.point;
    const n = hit.face.normal;
    return { point: [p.x, p.y, p.z], face: triangleOfVertex(hit.face.a), normal: [n.x, n.y, n.z] };
  }

  /** Nearest-point queries on the surface's BVH, for `bendShape`. */
  readonly closest: Closest = (x, y, z, out) => {
    const tree = this.mesh.geometry.boundsTree as MeshBVH | undefined;
    this.query.set(x, y, z);
    const found = tree ? tree.closestPointToPoint(this.query, this.info) : null;
    const p = found ? found.point : this.query;
    out[0] = p.x;
    out[1] = p.y;
    out[2] = p.z;
  };
}
