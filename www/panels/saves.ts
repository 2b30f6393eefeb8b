// The autosave's voice on the page: when the work was last saved, and the saves that could not be
// restored — kept aside, never overwritten — each offered for download or, on the user's word,
// forgotten. It stands apart from the message line, which every tool change clears.
import { savedAsFile, type Saved } from "../autosave";
import { byId, download, errorText } from "./dom";

export interface SavesActions {
  forget(key: number): Promise<void>;
}

function when(t: number): string {
  return new Date(t).toLocaleString(undefined, { dateStyle: "medium", timeStyle: "short" });
}

export class SavesPanel {
  private aside: Saved[] = [];
  private readonly notice = byId<HTMLElement>("save-notice");
  private readonly text = byId<HTMLElement>("save-notice-text");
  private readonly savedAt = byId<HTMLElement>("saved-at");
  private readonly fault = byId<HTMLElement>("save-problem");

  constructor(private readonly act: SavesActions) {
    byId("save-notice-download").addEventListener("click", () => {
      const s = this.aside[0];
      if (s) download(`kept-${s.key}.skelanim.json`, savedAsFile(s), "application/json");
    });
    byId("save-notice-forget").addEventListener("click", () => {
      const s = this.aside[0];
      if (!s) return;
      void this.act.forget(s.key).then(
        () => this.show(this.aside.slice(1), null),
        (e) => this.problem(`Could not forget that save: ${errorText(e)}`),
      );
    });
  }

  /** After the saves were read: the ones kept aside, and (if one was) the save that opened. */
  show(aside: Saved[], opened: Saved | null): void {
    this.aside = aside;
    const s = aside[0];
    if (!s) {
      this.notice.hidden = true;
      return;
    }
    const more = aside.length > 1 ? ` (${aside.length - 1} more kept after it)` : "";
    const now = opened ? ` The save from ${when(opened.savedAt)} is open instead.` : "";
    this.text.textContent =
      `Your work saved ${when(s.savedAt)}${s.label ? ` (“${s.label}”)` : ""} could not be restored: ${s.aside}. ` +
      `It is kept aside, not overwritten${more}.${now}`;
    this.notice.hidden = false;
    document.body.dataset.aside = String(aside.length);
  }

  /** A fault of the storage itself (blocked, full, missing): said until the next good save. */
  problem(text: string): void {
    this.fault.textContent = text;
    this.fault.hidden = false;
    this.savedAt.textContent = "Not saved";
    this.savedAt.classList.add("off");
  }

  saved(at: Date, recovered: boolean): void {
    this.savedAt.textContent = `Saved ${at.toLocaleTimeString(undefined, { timeStyle: "short" })}`;
    this.savedAt.title = `Your work was last saved in this browser at ${at.toLocaleString()}`;
    this.savedAt.classList.remove("off");
    if (recovered) this.fault.hidden = true;
  }
}
