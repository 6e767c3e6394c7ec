//! `esosmc completions` and `esosmc man`: the command line's own documents.

use super::common::{emit, output_error, run_error, Failure};
use super::Cli;
use esosmc::render::output::StagedDir;
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct ManArgs {
    /// Write the pages to DIR (the folder is replaced as a whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `esosmc completions SHELL`: the completion script on stdout.
pub(crate) fn completions(args: CompletionsArgs) -> Result<(), Failure> {
    use clap::CommandFactory;
    let CompletionsArgs { shell } = args;
    let mut cmd = Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut cmd, "esosmc", &mut script);
    emit(&String::from_utf8_lossy(&script))
}

/// `esosmc man [--out DIR]`: the manual page on stdout, or one page per
/// command in DIR.
pub(crate) fn man(args: ManArgs) -> Result<(), Failure> {
    use clap::CommandFactory;
    let ManArgs { out } = args;
    // Built, every subcommand carries its page name (`esosmc-run`).
    let mut cmd = Cli::command().disable_help_subcommand(true);
    cmd.build();
    let render = |man: &clap_mangen::Man| -> Result<Vec<u8>, Failure> {
        let mut page = Vec::new();
        man.render(&mut page).map_err(run_error)?;
        let mut page = title_first(&String::from_utf8_lossy(&page));
        // Before VERSION, where man pages have it; else at the end.
        let at = page.find("\n.SH VERSION\n").map_or(page.len(), |i| i + 1);
        page.insert_str(at, EXIT_STATUS);
        Ok(page.into_bytes())
    };
    let top = clap_mangen::Man::new(cmd.clone());
    let Some(out) = out else {
        return emit(&String::from_utf8_lossy(&render(&top)?));
    };
    let staged = StagedDir::new(&out).map_err(output_error)?;
    let pages: Vec<clap_mangen::Man> = std::iter::once(top)
        .chain(cmd.get_subcommands().cloned().map(clap_mangen::Man::new))
        .collect();
    for man in &pages {
        staged
            .write(&man.get_filename(), &render(man)?)
            .map_err(output_error)?;
    }
    staged.commit().map_err(output_error)?;
    emit(&format!(
        "wrote {} manual pages to {}\n",
        pages.len(),
        out.display()
    ))
}

/// The EXIT STATUS section of every manual page (roff).
const EXIT_STATUS: &str = r#".SH "EXIT STATUS"
.TP
\fB0\fR
Success.
.TP
\fB1\fR
The run failed (a diverging simulation: the message names the time, controller, channel and state).
.TP
\fB2\fR
Bad input (the message names the file, line and key), or output refused.
"#;

/// A page with its `.TH` title line first: the renderer puts its definition of
/// the apostrophe string (`.ie`/`.el`) above the title; below it the string
/// is defined just as well, and the page starts as man pages do.
fn title_first(page: &str) -> String {
    let mut lines: Vec<&str> = page.lines().collect();
    if let Some(i) = lines.iter().position(|l| l.starts_with(".TH ")) {
        let title = lines.remove(i);
        lines.insert(0, title);
    }
    lines.join("\n") + "\n"
}
