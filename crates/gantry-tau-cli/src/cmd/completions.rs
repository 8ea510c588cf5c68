//! `gantry-tau completions <shell>`: the shell completion script, printed to standard output.

use anyhow::Result;
use clap::CommandFactory;
use clap_complete::Shell;

/// Options of `gantry-tau completions`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Install, e.g.:\n  \
    bash:  gantry-tau completions bash > ~/.local/share/bash-completion/completions/gantry-tau\n  \
    zsh:   gantry-tau completions zsh > ~/.zfunc/_gantry-tau   (with ~/.zfunc in $fpath)\n  \
    fish:  gantry-tau completions fish > ~/.config/fish/completions/gantry-tau.fish\n  \
    PowerShell: gantry-tau completions powershell | Out-String | Invoke-Expression")]
pub struct Args {
    /// The shell to complete in.
    #[arg(value_enum)]
    pub shell: Shell,
    /// Print `{"shell": .., "script": ..}` instead of the bare script.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau completions`: writes the script for `args.shell` to standard output.
pub fn run(args: &Args) -> Result<()> {
    let mut cmd = crate::cli::Cli::command();
    let name = cmd.get_name().to_owned();
    if args.json {
        let mut script = Vec::new();
        clap_complete::generate(args.shell, &mut cmd, name, &mut script);
        return crate::json::print(&serde_json::json!({
            "shell": args.shell.to_string(),
            "script": String::from_utf8(script)?,
        }));
    }
    clap_complete::generate(args.shell, &mut cmd, name, &mut std::io::stdout());
    Ok(())
}
