// Every pointer tool, in toolbar order.
import { boneTool } from "./bone";
import { brushTool, eraserTool } from "./brush";
import { curveTool } from "./curve";
import { depthTool } from "./depth";
import { dragTool } from "./drag";
import { eyedropperTool } from "./eyedropper";
import { jointTool } from "./joint";
import { partsTool } from "./parts";
import { poseTool } from "./pose";
import { sketchTool } from "./sketch";
import type { Tool } from "./tool";
import type { ToolId } from "../store";

export const tools: Tool[] = [jointTool, boneTool, partsTool, poseTool, sketchTool, depthTool, curveTool, dragTool, eyedropperTool, brushTool, eraserTool];

export function tool(id: ToolId): Tool {
  return tools.find((t) => t.id === id) ?? poseTool;
}
