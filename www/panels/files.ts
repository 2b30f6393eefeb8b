// Files: one Open… (and drag and drop) for pictures, projects, rig.json, pose.json and keys.json,
// recognised by their content; Save project downloads the whole document with its picture, and
// Save rig, Save pose and Save keys download the parts in the command line's formats.
import type { Store } from "../store";
import { byId, download } from "./dom";

/** Files larger than this are refused before reading (the decoder also checks pixel size). */
const MAX_FILE_BYTES = 64 * 1024 * 1024;

export interface FileActions {
  open(name: string, bytes: Uint8Array): void;
  rigJson(): string;
  poseJson(): string;
  keysJson(): string;
  projectFile(): string;
  fail(e: unknown): void;
}

export function files(store: Store, stage: HTMLElement, act: FileActions): void {
  const input = byId<HTMLInputElement>("open-file");
  const read = async (file: File): Promise<void> => {
    if (file.size > MAX_FILE_BYTES) {
      store.set({ message: `“${file.name}” is too large to open (over 64 MB). Your work is kept.` });
      return;
    }
    act.open(file.name, new Uint8Array(await file.arrayBuffer()));
  };
  input.addEventListener("change", () => {
    const file = input.files?.[0];
    input.value = "";
    if (file) void read(file);
  });
  stage.addEventListener("dragover", (e) => {
    e.preventDefault();
    stage.classList.add("dragging");
  });
  stage.addEventListener("dragleave", () => stage.classList.remove("dragging"));
  stage.addEventListener("drop", (e) => {
    e.preventDefault();
    stage.classList.remove("dragging");
    const file = e.dataTransfer?.files?.[0];
    if (file) void read(file);
  });
  const save = (name: string, text: () => string) => () => {
    try {
      download(name, text(), "application/json");
    } catch (e) {
      act.fail(e);
    }
  };
  byId("save-rig").addEventListener("click", save("rig.json", act.rigJson));
  byId("save-pose").addEventListener("click", save("pose.json", act.poseJson));
  byId("save-keys").addEventListener("click", save("keys.json", act.keysJson));
  byId("save-project").addEventListener("click", save("character.skelanim.json", act.projectFile));
  store.subscribe((s) => {
    byId<HTMLButtonElement>("save-rig").disabled = (s.summary?.joints ?? 0) === 0;
    byId<HTMLButtonElement>("save-pose").disabled = !(s.summary?.rigged ?? false);
    byId<HTMLButtonElement>("save-keys").disabled = (s.summary?.keys.length ?? 0) === 0;
  });
}
