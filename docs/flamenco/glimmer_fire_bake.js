// SPDX-License-Identifier: GPL-3.0-or-later
//
// A Flamenco 3 job type that bakes a Glimmer Fire domain in parts, one task per part, all writing into one
// shared folder. Copy this file into the `scripts/` folder next to your Flamenco Manager and restart it;
// "Glimmer Fire Bake" then appears in Blender's Flamenco add-on as a job type.
//
// Every worker needs the Glimmer Fire extension installed and enabled in its Blender (4.5 or newer), because
// the `fire_bake` command comes from the extension. Each task runs
//     blender -b -y -c fire_bake <file.blend> --domain <domain> --frames <part> --output <folder>
// and exits non-zero when its part fails, so Flamenco marks the task failed and can retry it.
//
// Not tested against a running Flamenco here (the project's tests call the command's handler directly);
// the command line it builds is the one the README documents.

const JOB_TYPE = {
    label: "Glimmer Fire Bake",
    description: "Bake a Glimmer Fire domain in parts on the farm",
    settings: [
        { key: "domain", type: "string", required: true, default: "Fire",
          description: "Name of the fire domain to bake" },
        { key: "frames", type: "string", required: true,
          eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
          description: "Frames to bake, e.g. 1-250 (the simulation always starts at the domain's first frame)" },
        { key: "chunk_size", type: "int32", default: 40, required: true,
          description: "Frames per task; each task simulates the frames before its part again (fast, nothing is written)" },
        { key: "output", type: "string", subtype: "dir_path", required: true,
          description: "Shared folder for the frames; use a new folder whenever the scene or its settings change" },
        { key: "blendfile", type: "string", required: true, eval: "bpy.data.filepath", visible: "web",
          description: "Path of the .blend file" },
    ],
};

function compileJob(job) {
    const settings = job.settings;
    for (const part of frameChunker(settings.frames, settings.chunk_size)) {
        const task = author.Task(`fire-bake-${part}`, "blender");
        task.addCommand(author.Command("blender-render", {
            exe: "{blender}",
            exeArgs: "-b -y",
            argsBefore: ["-c", "fire_bake"],
            blendfile: settings.blendfile,
            args: ["--domain", settings.domain, "--frames", part, "--output", settings.output],
        }));
        job.addTask(task);
    }
}
