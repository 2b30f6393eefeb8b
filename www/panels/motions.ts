// The Motion panel's motions (§4.2): the built-in library and the motion-capture (BVH) files
// opened into the project, one list; for a BVH file, the plane it is seen on, on the spot or
// travelling, the stretch of the take used, and which of its joints are the head, hands and feet
// (found by name or by the skeleton's shape; the user names the ones it could not place).
import type { Choices } from "../api/Choices";
import type { End } from "../api/End";
import type { Follow } from "../api/Follow";
import type { Engine } from "../engine";
import type { Store } from "../store";
import { byId, errorText } from "./dom";

export interface MotionActions {
  engine(): Engine | null;
  /** The motion went onto the character: refresh the page. */
  applied(what: string): void;
}

/** What the engine says of a motion file (`web::motions::Info`). */
interface MotionInfo {
  name: string;
  seconds: number;
  frames: number;
  joints: string[];
  ends: Partial<Record<End, string>>;
  by_shape: End[];
  view: "front" | "side" | "auto";
  choices: Choices;
  problem: string | null;
}

const ENDS: [End, string][] = [
  ["head", "Head"],
  ["left_hand", "Left hand"],
  ["right_hand", "Right hand"],
  ["left_foot", "Left foot"],
  ["right_foot", "Right foot"],
];
const FILE = "file:";

/** What the character's bones take from a motion: its turns (formula 7) or its directions. */
export function follow(): Follow {
  return byId<HTMLSelectElement>("motion-follow").value === "directions" ? "directions" : "turns";
}

export function motionPanel(store: Store, act: MotionActions): { opened(name: string): void } {
  const select = byId<HTMLSelectElement>("library-motion");
  const group = byId<HTMLOptGroupElement>("opened-motions");
  const options = byId<HTMLElement>("bvh-options");
  const about = byId<HTMLElement>("bvh-about");
  const view = byId<HTMLSelectElement>("bvh-view");
  const travel = byId<HTMLInputElement>("bvh-travel");
  const start = byId<HTMLInputElement>("bvh-start");
  const end = byId<HTMLInputElement>("bvh-end");
  const mapping = byId<HTMLElement>("bvh-mapping");
  let info: MotionInfo | null = null;

  const fileName = (): string | null => (select.value.startsWith(FILE) ? select.value.slice(FILE.length) : null);

  /** The choices as the panel shows them. */
  const choices = (): Choices => {
    const map: Record<string, string> = {};
    for (const sel of mapping.querySelectorAll<HTMLSelectElement>("select[data-end]")) {
      if (sel.value) map[sel.dataset.end as string] = sel.value;
    }
    const e = end.value === "" ? undefined : Number(end.value);
    return {
      view: view.value as Choices["view"],
      travel: travel.checked,
      start: Number(start.value) || 0,
      ...(e !== undefined && Number.isFinite(e) ? { end: e } : {}),
      mapping: map,
      follow: follow(),
    } as Choices;
  };

  /** Shows the motion file chosen in the list: its length, its plane and its ends. */
  const show = (): void => {
    const name = fileName();
    const e = act.engine();
    options.hidden = name === null;
    if (name === null || !e) return;
    try {
      info = JSON.parse(e.motionInfo(name)) as MotionInfo;
    } catch (err) {
      about.textContent = errorText(err);
      return;
    }
    const c = info.choices;
    view.value = c.view;
    // A take's own rest (a T pose) is seldom the drawn pose: its files follow directions unless
    // the user chose otherwise for it.
    byId<HTMLSelectElement>("motion-follow").value = c.follow;
    travel.checked = c.travel;
    start.value = String(c.start);
    start.max = end.max = info.seconds.toFixed(2);
    end.value = c.end === undefined || c.end === null ? "" : String(c.end);
    end.placeholder = info.seconds.toFixed(2);
    const shaped = info.by_shape.length
      ? ` Told by the skeleton's shape: ${info.by_shape.map((x) => x.replace("_", " ")).join(", ")} — check them below.`
      : "";
    about.textContent = info.problem
      ? `${info.name}: ${info.problem}. Name the joints below.`
      : `${info.name}: ${info.seconds.toFixed(1)} s, ${info.frames} frames, ${info.joints.length} joints; ${c.view === "auto" ? "reads best" : "seen"} from the ${info.view === "side" ? "side" : "front"}.${shaped}`;
    mapping.replaceChildren(
      ...ENDS.map(([key, label]) => {
        const row = document.createElement("label");
        row.textContent = `${label} `;
        const sel = document.createElement("select");
        sel.dataset.end = key;
        sel.setAttribute("aria-label", `${label} joint`);
        const found = info?.ends[key];
        const auto = document.createElement("option");
        auto.value = "";
        auto.textContent = found ? `${found} (found)` : "— not found —";
        sel.append(auto);
        for (const j of info?.joints ?? []) {
          const o = document.createElement("option");
          o.value = j;
          o.textContent = j;
          sel.append(o);
        }
        sel.value = c.mapping[key] ?? "";
        row.append(sel);
        return row;
      }),
    );
    byId<HTMLDetailsElement>("bvh-joints").open = info.problem !== null || info.by_shape.length > 0;
  };

  /** The opened motion files in the list, kept in step with the project. */
  let listed = "";
  store.subscribe((s) => {
    const names = s.summary?.motions ?? [];
    const key = names.join("\n");
    if (key === listed) return;
    listed = key;
    const chosen = select.value;
    group.replaceChildren(
      ...names.map((n) => {
        const o = document.createElement("option");
        o.value = FILE + n;
        o.textContent = n;
        return o;
      }),
    );
    group.hidden = names.length === 0;
    if ([...select.options].some((o) => o.value === chosen)) select.value = chosen;
    show();
  });
  select.addEventListener("change", show);

  const apply = (): void => {
    const e = act.engine();
    if (!e) return;
    const name = fileName();
    const label = (select.selectedOptions[0]?.textContent ?? select.value).toLowerCase();
    let resting = "";
    let said = "";
    try {
      if (name === null) {
        resting = e.applyLibraryMotion(select.value, follow());
        said = `The ${label} is on the character.`;
      } else {
        const done = JSON.parse(e.applyMotionFile(name, JSON.stringify(choices()))) as {
          summary: string;
          resting: string;
        };
        resting = done.resting;
        said = `${name} is on the character: ${done.summary}.`;
      }
    } catch (err) {
      store.set({ message: `Cannot put ${name ?? `the ${label}`} on this character: ${errorText(err)}. Your work is kept.` });
      if (name !== null) show();
      return;
    }
    const rest = resting ? ` Nothing in it moves the ${resting.replaceAll("_", " ")}: those stay at rest.` : "";
    act.applied(`${said} Press Play (Space) to see it.${rest}`);
    if (name !== null) show();
  };
  byId("apply-library").addEventListener("click", apply);

  return {
    /** A motion file was opened: choose it, and put it on the character if it is rigged. */
    opened(name: string): void {
      select.value = FILE + name;
      show();
      if (store.state.summary?.rigged) {
        apply();
      } else {
        store.set({ hint: `Opened the motion ${name}: rig the character (Auto rig), then press Apply in the Motion panel.` });
      }
    },
  };
}
